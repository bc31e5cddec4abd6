"""The walking controller (firmware/core/walk_ctrl.c): its algebra against
the firmware's own rigid-body model, its bounds, and a walk in-process.

- Eq. 6-7 realised: with the supporting foot held rigidly (the model's
  constraint solve, independent of the controller's base-row solve) and
  the accepting foot pressing with the wrench the controller gives it, the
  torques give the base exactly the acceleration it commanded, and the
  pressing foot stays still.
- The swing foot (Eq. 4-5) gets the acceleration its impedance commands.
- Torques are saturated at the documented limits, NaN inputs never reach
  a drive.
- In-process, 10 s (the issue's acceptance test): no fall, at least 10
  steps and 1.0 m, the sensed ZMP inside the band except for at most
  0.25 s, |base pitch| < 10 degrees.
"""
import math

import numpy as np
import pytest

from bindings import fbd
from bindings import walk
from biped_hil.config import scenario
from biped_hil.run import session

Q_STAND = [-0.3, 0.6, -0.3, -0.3, 0.6, -0.3]
TAU_MAX = np.array([60.0, 80.0, 20.0] * 2)    # hip, knee, ankle: walk_params_default
WEIGHT = 16 * 9.81


@pytest.fixture(scope="module")
def lib(built):
    return built


def standing_state():
    q = np.array([0.0, 0.0, 0.0] + Q_STAND)
    ankle = fbd.foot_pose(q, fbd.LEFT)
    q[0] -= ankle[0]
    q[1] += 0.05 - ankle[1]
    return q, np.zeros(9)


def refs_at(q, base_offset=(0.0, 0.0, 0.0), swing_lift=0.0):
    ref_base = np.concatenate([q[:3] + np.asarray(base_offset), np.zeros(6)])
    ref_foot = np.zeros(18)
    ref_foot[0:3] = fbd.foot_pose(q, fbd.LEFT)
    ref_foot[9:12] = fbd.foot_pose(q, fbd.RIGHT)
    ref_foot[10] += swing_lift
    return ref_base, ref_foot


@pytest.mark.parametrize("offset", [(0.01, 0.0, 0.0), (0.0, -0.01, 0.0), (0.0, 0.0, 0.05), (0.005, 0.004, -0.03)])
def test_double_support_torques_realise_the_commanded_base_acceleration(lib, offset):
    q, qd = standing_state()
    qd[:3] = [0.02, -0.01, 0.0]     # no foot pitch rate: the rocking damper stays out of it
    ref_base, ref_foot = refs_at(q, offset)
    c = walk.Controller()
    o = c.step(q, qd, [0, WEIGHT / 2, 0] * 2, [1, 1], ref_base, ref_foot, [walk.SUPPORT, walk.ACCEPT],
               [0.0, WEIGHT / 2])
    assert o["support_leg"] == fbd.LEFT
    assert not o["flags"] & 0b1111, f"flags {o['flags']:#x}"   # no sole limit, saturation, singularity, bad input
    pressed = np.zeros((2, 3))
    pressed[fbd.RIGHT] = o["free_wrench"][fbd.RIGHT]
    qdd, _ = walk.constrained_accel(q, qd, o["tau"], [fbd.LEFT], wrench=pressed)
    np.testing.assert_allclose(qdd[:3], o["base_acc"], atol=2e-3 * max(1.0, np.abs(o["base_acc"]).max()))
    accept_acc = fbd.foot_jacobian(q, fbd.RIGHT) @ qdd + fbd.foot_jdot_qd(q, qd, fbd.RIGHT)
    np.testing.assert_allclose(accept_acc, 0.0, atol=2e-3)
    # The base impedance itself (Eq. 7 with a0_d = 0): a0 = -M0^-1 (B0 v + K0 e),
    # critically damped at 8 rad/s in x and z and 10 rad/s in pitch (walk_params_default).
    w = np.array([8.0, 8.0, 10.0])
    expected = -2 * w * qd[:3] + w ** 2 * np.asarray(offset)
    np.testing.assert_allclose(o["base_acc"], expected, rtol=1e-4, atol=1e-4)


def test_accepting_foot_at_rest_presses_with_its_load(lib):
    """f0 = K_u t_pad + w at the modulated setpoint z_c - t_pad: a foot at
    rest on the unloaded pad surface presses with w."""
    q, qd = standing_state()
    ref_base, ref_foot = refs_at(q)
    for load in (10.0, WEIGHT / 2, 0.9 * WEIGHT):
        o = walk.Controller().step(q, qd, [0, WEIGHT / 2, 0] * 2, [1, 1], ref_base, ref_foot,
                                   [walk.SUPPORT, walk.ACCEPT], [0.0, load])
        assert o["free_wrench"][fbd.RIGHT][1] == pytest.approx(load, abs=1e-3)


def test_single_support_realises_base_and_swing_foot_accelerations(lib):
    q, qd = standing_state()
    q[FBD_R := 6] -= 0.2       # right hip forward a little: the swing leg off the vertical
    q[7] += 0.4
    ref_base, ref_foot = refs_at(q, (0.0, 0.0, 0.02), swing_lift=0.01)
    c = walk.Controller()
    o = c.step(q, qd, [0, WEIGHT, 0, 0, 0, 0], [1, 0], ref_base, ref_foot, [walk.SUPPORT, walk.SWING])
    qdd, _ = walk.constrained_accel(q, qd, o["tau"], [fbd.LEFT], wrench=np.zeros((2, 3)))
    np.testing.assert_allclose(qdd[:3], o["base_acc"], atol=1e-2)
    swing_acc = fbd.foot_jacobian(q, fbd.RIGHT) @ qdd + fbd.foot_jdot_qd(q, qd, fbd.RIGHT)
    np.testing.assert_allclose(swing_acc, o["foot_acc"][fbd.RIGHT], atol=1e-2)
    # Lifting the setpoint 1 cm pulls the swing foot up.
    assert o["foot_acc"][fbd.RIGHT][1] > 0


def test_torques_are_saturated_at_the_documented_limits(lib):
    q, qd = standing_state()
    ref_base, ref_foot = refs_at(q, (0.3, -0.2, 0.5))
    o = walk.Controller().step(q, qd, [0, WEIGHT / 2, 0] * 2, [1, 1], ref_base, ref_foot,
                               [walk.SUPPORT, walk.ACCEPT], [0.0, WEIGHT / 2])
    assert np.all(np.abs(o["tau"]) <= TAU_MAX + 1e-6)
    assert o["flags"] & 0b10      # WALK_FLAG_TAU_SATURATED


def test_nan_inputs_never_reach_a_drive(lib):
    q, qd = standing_state()
    ref_base, ref_foot = refs_at(q)
    q_bad = q.copy()
    q_bad[4] = math.nan
    w = [0, WEIGHT / 2, 0, math.nan, math.nan, math.nan]
    o = walk.Controller().step(q_bad, qd, w, [1, 1], ref_base, ref_foot, [walk.SUPPORT, walk.ACCEPT],
                               [0.0, WEIGHT / 2])
    assert np.all(np.isfinite(o["tau"])) and np.all(np.abs(o["tau"]) <= TAU_MAX + 1e-6)
    assert o["flags"] & 0b10000   # WALK_FLAG_BAD_INPUT


def test_unloaded_support_foot_gets_no_ankle_torque_it_cannot_react(lib):
    """At the first cycles the feet rest on unloaded pads: the support ankle
    must not spin the light foot (its moment is held to what the measured
    load can react)."""
    q, qd = standing_state()
    ref_base, ref_foot = refs_at(q, (0.02, 0.0, 0.0))
    o = walk.Controller().step(q, qd, [0, 0.0, 0, 0, 0.0, 0], [1, 1], ref_base, ref_foot,
                               [walk.SUPPORT, walk.ACCEPT], [0.0, WEIGHT / 2])
    wc = o["support_wrench"]
    assert abs(wc[2] + 0.05 * wc[0]) < 1e-4     # zero moment about the ground point under the ankle
    assert o["flags"] & 0b1                     # WALK_FLAG_COP_LIMITED


@pytest.fixture(scope="module")
def walk_run(built, tmp_path_factory):
    out = tmp_path_factory.mktemp("walk")
    req = session.Request(scenario=scenario.load("walk"), out=out, transport="inprocess", quiet=True)
    return session.run(req), out


def test_walk_in_process_10_s(walk_run):
    s, out = walk_run
    assert s["duration_s"] == pytest.approx(10.0)
    assert not s["fell"], s["fall_reason"]
    assert s["steps"] >= 10
    assert s["distance_m"] >= 1.0
    assert s["time_outside_boundary_s"] <= 0.25
    assert s["single_support_s"] > 5.0          # the band was judged over a real walk
    truth = np.genfromtxt(out / "truth.csv", delimiter=",", names=True)
    assert np.degrees(np.abs(truth["base_pitch"]).max()) < 10.0


def test_walk_summary_zmp_is_the_sensed_one_within_the_sole(walk_run):
    s, _ = walk_run
    assert -0.05 <= s["zmp_min_m"] <= s["zmp_max_m"] <= 0.05


def step_response(truth, t0, t1, signal):
    t = truth["t"]
    before = (t > t0 - 0.5) & (t < t0)
    during = (t >= t0) & (t < t1)
    e = signal - signal[before].mean()
    steady = e[(t > t1 - 0.5) & (t < t1)].mean()
    return t[during] - t0, e[during], steady


def second_order(mass, damping, stiffness, force, duration, dt=1e-4):
    """x'' = (F - B x' - K x) / M from rest: (t, x)."""
    x = v = 0.0
    out = []
    for _ in range(int(duration / dt)):
        v += dt * (force - damping * v - stiffness * x) / mass
        x += dt * v
        out.append(x)
    return np.arange(1, len(out) + 1) * dt, np.array(out)


def rise_time(t, e, steady, level=0.632):
    return t[np.argmax(e >= level * steady)]


def run_scenario(name, tmp_path_factory):
    """(scenario, summary, truth) of an in-process session."""
    out = tmp_path_factory.mktemp(name)
    sc = scenario.load(name)
    s = session.run(session.Request(scenario=sc, out=out, transport="inprocess", quiet=True))
    return sc, s, np.genfromtxt(out / "truth.csv", delimiter=",", names=True)


@pytest.fixture(scope="module")
def base_push(built, tmp_path_factory):
    return run_scenario("base_push", tmp_path_factory)


def test_base_apparent_inertia_is_the_controllers_m0(lib):
    """M0 = the robot's own apparent inertia at the base with the feet down
    (z0 = 0.58 m), from the firmware's model: what makes a push meet (M0,
    B0, K0) although the controller measures no force at the base."""
    z0, l = 0.58, 0.3
    th = math.acos((z0 - 0.05) / (2 * l))
    q = np.array([0.0, z0, 0.0] + [-th, 2 * th, -th] * 2)
    lam = walk.base_apparent_inertia(q)
    np.testing.assert_allclose(walk.params()["base_mass"], lam, rtol=0.02)


def test_base_impedance_under_a_push(base_push):
    """Standing under the walking controller, a step push on the base gives
    the displacement of the second-order model (M0, B0, K0): steady state
    F / K0 within 10 %, 63 % rise time within 20 %."""
    sc, s, truth = base_push
    assert not s["fell"]
    p = walk.params()
    m0, k0 = p["base_mass"][0], p["base_stiffness"][0]
    b0 = 2 * p["base_zeta"] * math.sqrt(m0 * k0)
    f, t0, t1 = sc.push.force_n, sc.push.start_s, sc.push.start_s + sc.push.duration_s
    t, e, steady = step_response(truth, t0, t1, truth["base_x"])
    assert steady == pytest.approx(f / k0, rel=0.10)
    tm, xm = second_order(m0, b0, k0, f, t1 - t0)
    assert rise_time(t, e, steady) == pytest.approx(rise_time(tm, xm, f / k0), rel=0.20)
    # The push is along x: the base pitch and height stay put.
    _, ep, _ = step_response(truth, t0, t1, truth["base_pitch"])
    assert np.abs(ep).max() < 0.01


@pytest.fixture(scope="module")
def swing_push(built, tmp_path_factory):
    return run_scenario("swing_push", tmp_path_factory)


JOINTS = ("hip_l", "knee_l", "ankle_l", "hip_r", "knee_r", "ankle_r")


def test_swing_foot_impedance_under_a_step_force(swing_push):
    """Balancing on the left foot with the swing foot held at a fixed
    desired pose, a step force on the swing foot's ankle (read by its F/T
    sensor) displaces it as the second-order model (M_u, B_u, K_u) along x:
    M_u the leg's apparent mass at the foot at that pose (Lambda_xx, from the
    model), B_u = 2 zeta sqrt(M_u K_u) with zeta 0.7 in the air. Steady state
    F / K_u within 10 %, peak time within 20 %."""
    sc, s, truth = swing_push
    assert not s["fell"]
    p = walk.params()
    f, t0, t1 = sc.push.force_n, sc.push.start_s, sc.push.start_s + sc.push.duration_s
    ankle_x = truth["foot_r_x"] + 0.02 * np.sin(truth["foot_r_pitch"])   # foot CoM 2 cm below the ankle
    t, e, steady = step_response(truth, t0, t1, ankle_x)
    k_u = p["foot_stiffness"][0]
    assert steady == pytest.approx(f / k_u, rel=0.10)
    i0 = np.searchsorted(truth["t"], t0)
    q = np.array([truth[n][i0] for n in ("base_x", "base_z", "base_pitch")] + [truth["q_" + j][i0] for j in JOINTS])
    cols = [6, 7, 8]
    H = fbd.mass_matrix(q)[np.ix_(cols, cols)]
    J = fbd.foot_jacobian(q, fbd.RIGHT)[:, cols]
    m_u = 1.0 / (J @ np.linalg.inv(H) @ J.T)[0, 0]
    b_u = min(2 * p["foot_zeta"] * math.sqrt(m_u * k_u), m_u * p["foot_damping_cap"] / p["dt"])
    tm, xm = second_order(m_u, b_u, k_u, f, t1 - t0)
    window = t < 0.5
    assert t[window][np.argmax(e[window])] == pytest.approx(tm[np.argmax(xm[tm < 0.5])], rel=0.20)


@pytest.fixture(scope="module")
def ablation(built, tmp_path_factory):
    out = {}
    for modulation in (True, False):
        sc = scenario.load("walk")
        sc.modulation = modulation
        d = tmp_path_factory.mktemp(f"modulation_{modulation}")
        out[modulation] = session.run(session.Request(scenario=sc, out=d, transport="inprocess", quiet=True))
    return out


def test_modulation_softens_the_touchdown(ablation):
    """With the impedance modulation off (no damping raise, no setpoint
    override: the foot keeps tracking its swing reference into the pad,
    Eq. 4 in acceleration form with the sensed force), the first 150 ms
    after touchdown are measurably worse: a faster-changing load and a foot
    that bounces back up. Both walks still finish (docs/control.md, "The
    ablation")."""
    on, off = ablation[True], ablation[False]
    assert not on["fell"] and on["steps"] >= 10
    assert on["touchdown_peak_force_rate_n_s"] * 1.5 < off["touchdown_peak_force_rate_n_s"]
    assert on["touchdown_rebound_m"] * 3 < off["touchdown_rebound_m"]


def test_sole_limit_gives_up_base_x_not_pitch(lib):
    """A base reference far ahead asks more ankle moment than the sole can
    carry (to speed the base up, the centre of pressure must move behind
    it): the controller takes the x acceleration that puts the support's
    centre of pressure on the heel's margin, and the pitch acceleration it
    commands is still what the torques give (rigid-contact check)."""
    q, qd = standing_state()
    ref_base, ref_foot = refs_at(q, (0.10, 0.0, 0.02))     # 10 cm ahead: 6.4 m/s2 asked
    o = walk.Controller().step(q, qd, [0, WEIGHT, 0, 0, 0, 0], [1, 0], ref_base, ref_foot,
                               [walk.SUPPORT, walk.SWING])
    assert o["flags"] & (1 << 6)          # WALK_FLAG_BASE_X_RELAXED
    w = np.array([8.0, 8.0, 10.0])
    asked = w ** 2 * np.array([0.10, 0.0, 0.02])
    assert 0 < o["base_acc"][0] < 0.5 * asked[0]              # x gave way ...
    assert o["base_acc"][2] == pytest.approx(asked[2], rel=1e-4)   # ... pitch did not
    fx, fz, my = o["support_wrench"]
    ankle_z = fbd.foot_pose(q, fbd.LEFT)[1]
    cop = -(my + ankle_z * fx) / fz
    assert cop == pytest.approx(-(0.05 - 0.005), abs=1e-3)    # on the heel, less the margin
    qdd, _ = walk.constrained_accel(q, qd, o["tau"], [fbd.LEFT], wrench=np.zeros((2, 3)))
    np.testing.assert_allclose(qdd[:3], o["base_acc"], atol=5e-3)
