"""The node on the emulated Cortex-M4F in the loop (docs/mcu.md): the ARM
ELF on QEMU's mps2-an386, its UART link bridged onto vcan0 by
build/can-uart-bridge, biped-sim the plant, in lockstep. The paper's +20 N
through the push and a step after it gives the plant the same truth.csv,
to the byte, as the host build of the node over the same bus."""
import pytest

from biped_hil import scenario, session

pytestmark = pytest.mark.hil

DURATION_S = 2.5     # the push (1.8..2.0 s) and the landing after it; the emulated MCU in the VM is slow


def _run(out, node):
    req = session.Request(scenario=scenario.load("push20"), out=out, transport="socketcan",
                          duration_s=DURATION_S, quiet=True, node=node)
    return session.run(req)


def test_push20_on_the_mcu_gives_the_host_nodes_truth(vcan, tmp_path):
    m4 = _run(tmp_path / "m4", "m4")
    host = _run(tmp_path / "host", "host")
    assert not m4["fell"] and m4["model_valid"] and m4["bus_frames_missing"] == 0
    assert m4["duration_s"] == host["duration_s"] == DURATION_S
    assert (tmp_path / "m4" / "truth.csv").read_bytes() == (tmp_path / "host" / "truth.csv").read_bytes()
