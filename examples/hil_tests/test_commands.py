"""FW_CMD is authenticated: one without the key is refused and counted as
forged, one signed with the session's key switches the compensator on
with a new gain. FW_STATUS's st_k_gain reads 0 while the compensator is
off, its gain once it is on."""
import pytest


@pytest.mark.hil(scenario="stand", comp=False, key=True, duration_s=2.0)
def test_a_command_without_the_key_is_refused_and_with_it_switches_the_compensator(hil):
    hil.wait_for("FW_STATUS", lambda s: s["st_cycle"] >= 50, cycles=2000)
    ON = hil.choice("fc_comp_mode", "ON")                   # its value in protocol/biped.dbc
    before = hil.status["st_k_gain"]
    hil.send("FW_CMD", sign=False, fc_comp_mode=ON, fc_params_valid=1, fc_k_gain=5.0, fc_boundary=0.07)
    hil.wait_for("FW_STATUS", lambda s: s.get("dg_cmd_forged") == 1, cycles=100)
    assert hil.status["st_k_gain"] == before                 # unchanged

    hil.send("FW_CMD", fc_comp_mode=ON, fc_params_valid=1, fc_k_gain=5.0, fc_boundary=0.07)
    hil.wait_for("FW_STATUS", lambda s: s["st_k_gain"] == 5.0, cycles=100)
    assert before == 0.0                                     # it was off
    # A counter rides one FW_STATUS in twelve (multiplexed): wait for its own.
    hil.wait_for("FW_STATUS", lambda s: s.get("dg_cmd_accepted") == 1, cycles=100)
    assert hil.counters["cmd_forged"] == 1
    if hil.options.node == "host":                           # the host node writes its state at exit
        assert hil.node_stats()["params"]["zmp_comp.k_gain"] == 5
