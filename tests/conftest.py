import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

from biped_hil import paths  # noqa: E402
from biped_hil.run import vm  # noqa: E402


def pytest_configure(config):
    config.addinivalue_line("markers", "hil: runs over SocketCAN (vcan0); 'make test' runs these in the VM")


@pytest.fixture(scope="session")
def built():
    missing = [b for b in (paths.FW_BIN, paths.SIM_BIN, paths.INPROC_BIN, paths.BUILD / "codec-check")
               if not b.exists()]
    if missing:
        pytest.fail(f"not built: {', '.join(map(str, missing))}; run 'make'")
    return paths


@pytest.fixture(scope="session")
def vcan(built):
    """A HIL test needs vcan0 here; it fails (never skips) without it."""
    if not vm.host_can_run("vcan0"):
        pytest.fail("no CAN FD vcan0 on this host: run the HIL tests with 'make test' "
                    "(boots the VM) or create vcan0 with 'make vcan'")
    return "vcan0"


def run(cmd, **kw):
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=kw.pop("timeout", 300),
                          **kw)
