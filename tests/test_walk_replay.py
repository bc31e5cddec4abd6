"""The walking controller sees nothing but the bus (the firmware never reads
plant truth, docs/firmware.md), and bad sensor data meets the
documented reaction, never a torque spike.

A recorded in-process walk's bus.log holds every frame the node received
and sent. Replaying only the devices' frames into a fresh node (the same
fw_app code, through the bindings, with no plant, no truth.csv and no
clock) must give back every command and status frame byte for byte: the
node's output is a function of its bus input alone.

The same replay with faults injected at mid single support shows the
reactions (docs/firmware.md, "Bad input"):
- a missing foot sensor frame: the last accepted value is held, and no
  torque jumps faster from one cycle to the next than the fault-free walk's
  own largest jump of that joint (that is what "no spike" means here);
  after the watchdog's 10 cycles the node latches SAFE and commands
  damping only (tau = -5 qd);
- a "NaN-equivalent" encoder value (0x8000, outside the DBC range): the
  frame is rejected and counted, the drive's angles dead-reckoned from its
  last rates; no spike either.
"""
import numpy as np
import pytest

from bindings import fwapp
from biped_hil.bus import candump, protocol
from biped_hil.config import scenario
from biped_hil.run import session

FEEDBACK_IDS = {0x181, 0x182, 0x191, 0x192, 0x1A0}
OUTPUT_IDS = (0x101, 0x102, 0x300)
SYNC_ID = 0x080
WALK = {"--mode": "walk", "--modulation": "on"}
TAU_MAX = np.array([60.0, 80.0, 20.0] * 2)


def read_cycles(bus_log):
    """[(feedback frames [(id, bytes)], outputs {id: bytes})] per cycle."""
    cycles = []
    for cid, payload in candump.read(bus_log).frames():
        if cid == SYNC_ID:
            cycles.append(([], {}))
        elif cid in FEEDBACK_IDS:
            cycles[-1][0].append((cid, payload))
        elif cid in OUTPUT_IDS:
            cycles[-1][1][cid] = payload
    return cycles


def torques(frames):
    out = []
    for cid in (0x101, 0x102):
        m = protocol.decode(cid, frames[cid])
        side = "l" if cid == 0x101 else "r"
        out += [m[f"tau_cmd_{j}_{side}"] for j in ("hip", "knee", "ankle")]
    return np.array(out)


@pytest.fixture(scope="module")
def recording(built, tmp_path_factory):
    out = tmp_path_factory.mktemp("walk_rec")
    req = session.Request(scenario=scenario.load("walk"), out=out, transport="inprocess", duration_s=3.0,
                          quiet=True)
    s = session.run(req)
    assert not s["fell"]
    return read_cycles(out / "bus.log")


def nominal_envelope(cycles):
    """Per joint, the largest cycle-to-cycle torque change of the fault-free
    walk: a torque that never jumps faster than the controller does by
    itself has no spike."""
    tau = np.array([torques(o) for _, o in cycles[300:]])
    return np.abs(np.diff(tau, axis=0)).max(axis=0)


def assert_no_spike(outputs, cycles, k0, k1):
    envelope = nominal_envelope(cycles)
    tau = np.array([torques(o) for o in outputs[k0 - 1:k1 + 1]])
    assert np.all(np.abs(tau) <= TAU_MAX + 1e-6)
    steps = np.abs(np.diff(tau, axis=0))
    assert np.all(steps <= envelope + 1e-6), (steps.max(axis=0), envelope)


def joint_rates(feedback):
    out = []
    for cid in (0x181, 0x182):
        m = protocol.decode(cid, dict(feedback)[cid])
        side = "l" if cid == 0x181 else "r"
        out += [m[f"qd_{j}_{side}"] for j in ("hip", "knee", "ankle")]
    return np.array(out)


def replay(cycles, fault=None):
    """Feeds the recorded device frames to a fresh node; fault(k, cid, payload)
    returns the payload to deliver (None: drop it)."""
    app = fwapp.App(options=WALK)
    outputs = []
    for k, (feedback, _) in enumerate(cycles):
        app.begin()
        for cid, payload in feedback:
            if fault is not None:
                payload = fault(k, cid, payload)
                if payload is None:
                    continue
            app.rx(cid, payload)
        outputs.append(app.end_raw())
    return app, outputs


def test_node_output_is_a_function_of_its_bus_input_alone(recording):
    _, outputs = replay(recording)
    assert len(outputs) == 3000
    mismatched = [k for k, (got, (_, want)) in enumerate(zip(outputs, recording)) if got != want]
    assert mismatched == []


# Mid single support of the first step: gait time 0.975 s, the walk started
# at cycle 300 (walk_settle_cycles).
K_FAULT = 300 + 975


def test_missing_foot_sensor_frames_hold_then_go_safe(recording):
    def drop_ft_l(k, cid, payload):
        return None if (cid == 0x191 and k >= K_FAULT) else payload

    app, outputs = replay(recording[:K_FAULT + 40], drop_ft_l)
    wd = fwapp.watchdog_cycles()
    # Held values while the watchdog counts: no spike.
    assert_no_spike(outputs, recording, K_FAULT, K_FAULT + wd - 2)
    # Then SAFE, latched, with the damping-only law tau = -kd qd (kd 5 N.m.s/rad).
    status = [protocol.decode(0x300, o[0x300]) for o in outputs[K_FAULT + wd:]]
    assert all(s["st_state"] == 2 for s in status)
    assert all(s["st_faults"] & (1 << 2) for s in status)     # wd_ft_l
    for k in range(K_FAULT + wd, K_FAULT + 40):
        np.testing.assert_allclose(torques(outputs[k]), -5.0 * joint_rates(recording[k][0]), atol=0.01)
    assert app.state == 2


def test_nan_equivalent_encoder_value_is_rejected_and_held(recording):
    def corrupt_hip(k, cid, payload):
        if cid != 0x181 or not (K_FAULT <= k < K_FAULT + 3):
            return payload
        m = protocol.decode(cid, payload)
        m["q_hip_l"] = -3.2768             # raw 0x8000: outside the DBC's [-3.1416|3.1416]
        return protocol.encode("LEG_FB_L", m, strict=False)[1]

    app, outputs = replay(recording[:K_FAULT + 20], corrupt_hip)
    assert app.counters["rx_out_of_range"] == 3
    assert app.state == 3                   # still walking: 3 cycles are within the watchdog
    assert_no_spike(outputs, recording, K_FAULT, K_FAULT + 19)


@pytest.fixture(scope="module")
def pushed(built, tmp_path_factory):
    """A walk pushed with +15 N at 1.8-2.0 s, the compensator on."""
    out = tmp_path_factory.mktemp("walk_push")
    req = session.Request(scenario=scenario.load("walk"), out=out, transport="inprocess", duration_s=2.2,
                          push_n=15.0, quiet=True)
    session.run(req)
    return read_cycles(out / "bus.log")


def test_compensator_switch_over_the_bus_takes_effect_in_the_same_cycle(pushed):
    """FW_CMD comp_mode OFF in the cycle the compensator is active: that
    cycle's status already says inactive (K_gain 0); ON with new parameters
    shows them in that cycle's status too."""
    statuses = [protocol.decode(0x300, out[0x300]) for _, out in pushed]
    k_on = next(k for k, st in enumerate(statuses) if st["st_comp_active"])
    assert statuses[k_on + 1]["st_comp_active"] == 1          # it would have stayed active
    app = fwapp.App(options=WALK)
    for k, (feedback, _) in enumerate(pushed[:k_on + 3]):
        app.begin()
        for cid, payload in feedback:
            app.rx(cid, payload)
        if k == k_on:
            app.command(fc_comp_mode=1)
        if k == k_on + 2:
            app.command(fc_comp_mode=2, fc_params_valid=1, fc_k_gain=2.5, fc_boundary=0.06)
        st = protocol.decode(0x300, app.end_raw()[0x300])
        if k == k_on - 1:
            assert st["st_k_gain"] == pytest.approx(3.0)       # on (the default K_gain), about to act
        if k in (k_on, k_on + 1):
            assert st["st_comp_active"] == 0 and st["st_k_gain"] == 0
        if k == k_on + 2:
            assert st["st_k_gain"] == pytest.approx(2.5) and st["st_band"] == pytest.approx(0.06)


def test_the_status_reports_the_gain_the_node_applies(pushed):
    """A K_gain that FW_CMD accepts (its range, 0..600, is the status's)
    comes back in FW_STATUS as it is, not clamped to some smaller copy."""
    app = fwapp.App(options=WALK)
    for k, (feedback, _) in enumerate(pushed[:3]):
        app.begin()
        for cid, payload in feedback:
            app.rx(cid, payload)
        if k == 1:
            app.command(fc_comp_mode=2, fc_params_valid=1, fc_k_gain=50.0, fc_boundary=0.07)
        st = protocol.decode(0x300, app.end_raw()[0x300])
    assert st["st_k_gain"] == pytest.approx(50.0) and st["st_band"] == pytest.approx(0.07)
