import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

from biped_hil import paths  # noqa: E402

# tests/test_plugin.py tests the biped_hil plugin in pytest's own way.
pytest_plugins = ("pytester",)


@pytest.fixture(scope="session")
def built():
    missing = [b for b in (paths.FW_BIN, paths.SIM_BIN, paths.INPROC_BIN, paths.BUILD / "codec-check")
               if not b.exists()]
    if missing:
        pytest.fail(f"not built: {', '.join(map(str, missing))}; run 'make'")
    return paths


def run(cmd, **kw):
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=kw.pop("timeout", 300),
                          **kw)


# The HIL suite's own (tests/hil/): the plugin gives hil_iface.
@pytest.fixture(scope="session")
def both_transports(hil_iface):
    """`both_transports(name, base, duration_s, push_n=None)`: one scenario
    through the harness's runner over SocketCAN and in-process, as
    {transport: (out dir, summary)}, for the tests that hold them equal."""
    from biped_hil.config import scenario
    from biped_hil.run import session

    def run(name, base, duration_s, push_n=None):
        out = {}
        for transport in ("socketcan", "inprocess"):
            req = session.Request(scenario=scenario.load(name), out=base / transport, transport=transport,
                                  iface=hil_iface, duration_s=duration_s, push_n=push_n, quiet=True)
            out[transport] = (req.out, session.run(req))
        return out
    return run
