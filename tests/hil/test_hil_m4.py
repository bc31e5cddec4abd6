"""The node on the emulated Cortex-M4F in the loop (docs/mcu.md): the ARM
ELF on QEMU's mps2-an386, its UART link bridged onto vcan0 by
build/can-uart-bridge, biped-sim the plant, in lockstep. The paper's +20 N
through the push and a step after it gives the plant the same truth.csv,
to the byte, as the host build of the node over the same bus."""
import pytest

from biped_hil.config import scenario
from biped_hil.run import session

pytestmark = pytest.mark.hil

DURATION_S = 2.5     # the push (1.8..2.0 s) and the landing after it; the emulated MCU in the VM is slow


def _run(out, node):
    req = session.Request(scenario=scenario.load("push20"), out=out, transport="socketcan",
                          duration_s=DURATION_S, quiet=True, node=node)
    return session.run(req)


def test_push20_on_the_mcu_gives_the_host_nodes_truth(hil_iface, tmp_path):
    m4 = _run(tmp_path / "m4", "m4")
    host = _run(tmp_path / "host", "host")
    assert not m4["fell"] and m4["model_valid"] and m4["bus_frames_missing"] == 0
    assert m4["duration_s"] == host["duration_s"] == DURATION_S
    assert (tmp_path / "m4" / "truth.csv").read_bytes() == (tmp_path / "host" / "truth.csv").read_bytes()


def test_with_the_mcu_gone_the_plant_sees_no_sync_and_exits_4(hil_bus, tmp_path):
    """QEMU killed mid-session: the bridge ends when the board's side
    closes, and the plant, which steps only on SYNC, gives up after its
    idle timeout with exit 4 and a message naming the controller. The
    plant starts first and its idle timeout covers the board's boot under
    emulation (a boot SYNC every 100 ms of board time, seconds here)."""
    import signal
    import subprocess
    import tempfile
    import time
    from pathlib import Path

    from biped_hil.mcu import m4
    from biped_hil import paths

    
    m4.require()
    idle_s = 20
    with tempfile.TemporaryDirectory(prefix="biped-m4-") as tmp, hil_bus([0x080]) as bus:
        link = Path(tmp) / "link.sock"
        sim = subprocess.Popen([str(paths.SIM_BIN), "--out", str(tmp_path), "--duration", "600", "--quiet",
                                "--idle-timeout-s", str(idle_s)], stderr=subprocess.PIPE, text=True)
        qemu = subprocess.Popen(m4.qemu_argv(link, ["--mode", "stand", "--quiet"]), stdin=subprocess.DEVNULL,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        bridge = subprocess.Popen([str(paths.BRIDGE_BIN), "--socket", str(link), "--quiet"],
                                  stderr=subprocess.PIPE, text=True)
        try:
            syncs, deadline = 0, time.monotonic() + 300
            while syncs < 300 and time.monotonic() < deadline and sim.poll() is None:
                syncs += bus.recv(timeout=5) is not None      # lockstep: the plant answers each
            assert syncs >= 300 and sim.poll() is None, (syncs, sim.poll())
            qemu.send_signal(signal.SIGKILL)
            qemu.wait(timeout=10)
            assert sim.wait(timeout=idle_s + 30) == 4
            assert f"no SYNC for {idle_s} s" in sim.stderr.read()
            assert bridge.wait(timeout=10) == 0, bridge.stderr.read()   # the board's side went away
        finally:
            for p in (qemu, bridge, sim):
                if p.poll() is None:
                    p.kill()
                    p.wait()
