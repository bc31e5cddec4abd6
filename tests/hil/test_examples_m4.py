"""The examples' push test on the emulated Cortex-M4F node, as a user runs
it: `pytest --biped-node m4 -k push examples/hil_tests` (already in the
VM here, so the plugin runs it right away)."""
import subprocess
import sys

import pytest

from biped_hil import paths

pytestmark = pytest.mark.hil


def test_the_push_example_passes_on_the_m4_node(hil_iface, tmp_path):
    argv = [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-q", "--biped-node", "m4",
            "--biped-iface", hil_iface, "-k", "push", f"--basetemp={tmp_path}", "examples/hil_tests"]
    r = subprocess.run(argv, cwd=paths.ROOT, capture_output=True, text=True, timeout=1200)
    assert r.returncode == 0, r.stdout[-4000:] + r.stderr[-2000:]
    assert "1 passed, 3 deselected" in r.stdout
