"""Inside a kernel with CAN: a missing interface, a classic-CAN interface,
and a missing peer each give a one-line error naming the fix."""
import subprocess

import pytest

from biped_hil import paths

from conftest import run

pytestmark = pytest.mark.hil


@pytest.mark.parametrize("binary,extra", [("biped-fw", []), ("biped-sim", ["--out", "/tmp"])])
def test_missing_interface(hil_iface, binary, extra):
    r = run([paths.BUILD / binary, "--iface", "vcan9", *extra])
    assert r.returncode == 3
    assert "'vcan9' does not exist" in r.stderr and "make vcan" in r.stderr


def test_classic_can_interface_is_refused(hil_iface):
    subprocess.run(["ip", "link", "add", "dev", "vcan7", "type", "vcan"], check=True)
    subprocess.run(["ip", "link", "set", "vcan7", "mtu", "16"], check=True)
    subprocess.run(["ip", "link", "set", "up", "vcan7"], check=True)
    try:
        r = run([paths.FW_BIN, "--iface", "vcan7"])
        assert r.returncode == 3
        assert "not CAN FD" in r.stderr and "make vcan" in r.stderr
    finally:
        subprocess.run(["ip", "link", "del", "vcan7"], check=True)


def test_firmware_without_devices(hil_iface):
    r = run([paths.FW_BIN, "--boot-timeout-s", "1", "--quiet"])
    assert r.returncode == 4
    assert "no device answered SYNC" in r.stderr and "biped-sim" in r.stderr


def test_plant_without_controller(hil_iface, tmp_path):
    r = run([paths.SIM_BIN, "--out", tmp_path, "--idle-timeout-s", "1", "--quiet"])
    assert r.returncode == 4
    assert "no SYNC for 1 s" in r.stderr
