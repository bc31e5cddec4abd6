"""The controller's node logic through its bindings, with cantools-encoded
frames: every kind of bad frame gets its counted rejection, the watchdog
trips SAFE after the documented cycles, and no input makes a torque spike."""
import math

import pytest

from biped_hil.bus import protocol, secoc

from bindings import fwapp
from bindings.fwapp import App, stand_torques, watchdog_cycles

STAND, SAFE, STANDBY = 1, 2, 0
CMD_L, CMD_R, STATUS = 0x101, 0x102, 0x300


@pytest.fixture
def app(built):
    a = App()
    for _ in range(3):
        a.step()
    return a


def test_a_clean_cycle(app):
    app.begin()
    app.feedback()
    assert app.complete
    out = app.end()
    assert set(out) == {CMD_L, CMD_R, STATUS}
    assert out[STATUS]["st_state"] == STAND and out[STATUS]["st_cycle"] == 3
    assert out[CMD_L]["cmd_l_counter"] == 3
    assert all(v == 0 for v in app.counters.values())


@pytest.mark.parametrize("frame,counter", [
    ((0x7FF, bytes(8)), "rx_unknown"),
    ((0x080, bytes(5)), "rx_unknown"),               # a SYNC from another master: not consumed here
    ((0x181, bytes(8)), "rx_bad_len"),
    ((0x1A0, bytes(16)), "rx_bad_len"),
    ((0x181, bytes(20)), "rx_bad_crc"),
])
def test_malformed_frames_are_counted(app, frame, counter):
    app.begin()
    app.rx(*frame)
    assert app.counters[counter] == 1
    assert sum(app.counters.values()) == 1


@pytest.mark.parametrize("name,values", [
    ("FOOT_FT_L", {"fz_l": 1600.0}),
    ("FOOT_FT_R", {"my_r": -61.0}),
    ("LEG_FB_L", {"q_knee_l": 3.2}),
    ("LEG_FB_R", {"qd_hip_r": 31.0}),
    ("IMU_DATA", {"imu_ax": -301.0}),
    ("FW_CMD", {"fc_command": 9}),
])
def test_out_of_range_values_are_rejected_whole(app, name, values):
    app.begin()
    msg = protocol.database().get_message_by_name(name)
    counter = [s.name for s in msg.signals if s.name.endswith("_counter")][0]
    if name == "FW_CMD":     # authentic, so that the range check is what rejects it
        app.rx(*secoc.sign(fwapp.TEST_KEY, {counter: 1, **values}, app.cycle, strict=False))
    else:
        app.rx(*protocol.encode(name, {counter: app.cycle & 0xFF, **values}, strict=False))
    assert app.counters["rx_out_of_range"] == 1
    assert not app.complete


def test_stale_and_repeated_counters(app):
    app.begin()
    app.feedback(cycle=app.cycle - 1)                       # last cycle's frames: stale
    assert app.counters["rx_stale"] == 5 and not app.complete
    app.feedback()
    assert app.complete
    app.feedback()                                          # a second copy in the same cycle
    assert app.counters["rx_stale"] == 10
    cmd = app.sender.command(app.cycle, fc_command=0)
    app.rx(*cmd)
    app.rx(*cmd)                                            # a replayed command
    assert app.counters["cmd_replayed"] == 1 and app.counters["cmd_accepted"] == 1
    app.end()


def test_watchdog_trips_after_the_documented_cycles(app):
    limit = watchdog_cycles()
    assert limit == 10    # docs/firmware.md
    for i in range(1, limit + 1):
        app.begin()
        app.feedback(skip=("FOOT_FT_R",))
        out = app.end()
        assert out[STATUS]["st_state"] == (SAFE if i == limit else STAND), i
    assert app.faults == 1 << 3     # F/T R
    assert app.counters["fb_missed"] == limit
    # SAFE is latched: fresh feedback does not leave it, RESET does.
    out = app.step()
    assert out[STATUS]["st_state"] == SAFE
    app.begin()
    app.feedback()
    app.command(fc_command=4)
    assert app.end()[STATUS]["st_state"] == STANDBY and app.faults == 0


def test_safe_law_damps_fresh_joints_and_zeroes_stale_ones(app):
    app.begin()
    app.command(fc_command=3)                                                 # SAFE on command
    app.feedback(skip=("LEG_FB_R",), qd_hip_l=2.0, qd_knee_l=-1.0)
    out = app.end()
    assert out[STATUS]["st_state"] == SAFE and out[STATUS]["st_faults"] & (1 << 5)
    assert out[CMD_L]["tau_cmd_hip_l"] == pytest.approx(-10.0)
    assert out[CMD_L]["tau_cmd_knee_l"] == pytest.approx(5.0)
    assert all(out[CMD_R][k] == 0 for k in ("tau_cmd_hip_r", "tau_cmd_knee_r", "tau_cmd_ankle_r"))


def test_standby_commands_zero_torque(built):
    a = App(autostart=False)
    out = a.step(q_knee_l=0.2)
    assert out[STATUS]["st_state"] == STANDBY
    assert all(v == 0 for k, v in out[CMD_L].items() if k.startswith("tau_cmd"))
    a.begin()
    a.command(fc_command=1)
    a.feedback()
    assert a.end()[STATUS]["st_state"] == STAND


def test_status_multiplexes_every_counter(app):
    app.begin()
    app.rx(0x7FF, bytes(8))
    app.rx(0x7FF, bytes(8))
    app.feedback()
    seen = {}
    for _ in range(12):     # FW_DIAG_SLOTS
        st = app.end()[STATUS]
        seen.update({k: v for k, v in st.items() if k.startswith("dg_")})
        app.begin()
        app.feedback()
    app.end()
    assert seen["dg_rx_unknown"] == 2 and seen["dg_last_fb_cycle_lo"] >= 3
    assert len(seen) == 12


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, 1e30])
def test_no_input_makes_a_torque_spike(built, bad):
    q = [-0.3, 0.6, -0.3, -0.3, 0.6, -0.3]
    for i in range(6):
        for field in ("q", "qd", "pitch"):
            qq, qd, pitch = list(q), [0.0] * 6, 0.0
            if field == "q":
                qq[i] = bad
            elif field == "qd":
                qd[i] = bad
            else:
                pitch = bad
            tau = stand_torques(qq, qd, pitch)
            assert all(math.isfinite(t) and abs(t) <= 50.0 for t in tau), (field, i, tau)


def test_nominal_posture_needs_only_gravity_torques(built):
    tau = stand_torques([-0.3, 0.6, -0.3, -0.3, 0.6, -0.3], [0.0] * 6)
    # Knee carries half the weight on a 0.3 rad bend: a few N.m, negative (extend).
    assert -8.0 < tau[1] < -3.0 and tau[1] == pytest.approx(tau[4])
    assert tau[2] == pytest.approx(0.0, abs=1e-6)
