"""The firmware's floating-base model (firmware/core/fbd.c) against
independent references, never against itself:

- a reference model written here in float64 from the geometry of
  docs/plant.md: its own planar kinematics, velocities and Jacobians by
  complex-step differentiation (exact to rounding), H from the kinetic
  energy, the bias from Lagrange's equations, gravity from the potential;
- the ODE plant itself (build/dyn-probe): generalized accelerations for
  given states and torques, in the air.

The firmware computes in float32, so each reference is evaluated at the
float32-rounded state the firmware actually sees."""
import json

import numpy as np
import pytest

from bindings import fbd
from conftest import run

# docs/plant.md, restated rather than read from the firmware.
G = 9.81
L_THIGH = L_SHANK = 0.3
FOOT_COM_BELOW_ANKLE = 0.02
MASS = np.array([10.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0])
I_ROD = 1.0 * 0.3 ** 2 / 12
I_FOOT = 1.0 * (0.10 ** 2 + 0.04 ** 2) / 12
INERTIA = np.array([10.0 * (0.20 ** 2 + 0.30 ** 2) / 12, I_ROD, I_ROD, I_FOOT, I_ROD, I_ROD, I_FOOT])
Q_MIN = np.array([-1.7, -0.05, -0.8] * 2)   # joint stops (the dynamics do not need them, they keep states human)
Q_MAX = np.array([0.7, 2.4, 0.8] * 2)
WEIGHTS = np.stack([MASS, MASS, INERTIA], axis=1)   # per body, per (vx, vz, w)
N_STATES = 40


# ---------------------------------------------------------------- reference model

def _down(th):
    return np.array([-np.sin(th), -np.cos(th)])


def kinematics(q):
    """(7, 3) CoM x, z, pitch of the bodies, (2, 3) ankle x, z, foot pitch, and
    (2, 3, 2) hip, knee, ankle points per leg. Works on complex q, for
    complex-step derivatives."""
    hip = np.array([q[0], q[1]])
    bodies, feet, joints = [np.array([q[0], q[1], q[2]])], [], []
    for leg in range(2):
        th_t = q[2] + q[3 + 3 * leg]
        th_s = th_t + q[4 + 3 * leg]
        th_f = th_s + q[5 + 3 * leg]
        knee = hip + L_THIGH * _down(th_t)
        ankle = knee + L_SHANK * _down(th_s)
        bodies += [np.r_[hip + 0.5 * L_THIGH * _down(th_t), th_t], np.r_[knee + 0.5 * L_SHANK * _down(th_s), th_s],
                   np.r_[ankle + FOOT_COM_BELOW_ANKLE * _down(th_f), th_f]]
        feet.append(np.r_[ankle, th_f])
        joints.append([hip, knee, ankle])
    return np.array(bodies), np.array(feet), np.array(joints)


def ddt(f, q, qd, h=1e-30):
    """d/dt f(q + t qd) at t = 0 by complex step: no subtraction, so exact to rounding."""
    return np.imag(f(np.asarray(q, dtype=complex) + 1j * h * np.asarray(qd, dtype=float))) / h


def jacobian(f, q):
    return np.stack([ddt(f, q, np.eye(9)[k]) for k in range(9)], axis=-1)


def bodies_of(q):
    return kinematics(q)[0]


def feet_of(q):
    return kinematics(q)[1]


def kinetic_energy(q, qd):
    v = ddt(bodies_of, q, qd)   # (7, 3): vx, vz, w
    return 0.5 * np.sum(WEIGHTS * v ** 2)


def potential(q):
    return G * np.sum(MASS * bodies_of(q)[:, 1])


def mass_matrix_ref(q):
    J = jacobian(bodies_of, q)   # (7, 3, 9)
    return np.einsum("bi,bik,bil->kl", WEIGHTS, J, J)


def gravity_ref(q, eps=1e-6):
    """dV/dq by central differences."""
    return np.array([(potential(q + eps * e) - potential(q - eps * e)) / (2 * eps) for e in np.eye(9)])


def bias_ref(q, qd, eps=1e-6):
    """Lagrange: d/dt(dT/dqd) - dT/dq + dV/dq at qdd = 0, i.e. Hdot qd - 1/2 qd^T dH/dq qd + g."""
    hdot = (mass_matrix_ref(q + eps * qd) - mass_matrix_ref(q - eps * qd)) / (2 * eps)
    dt_dq = np.array([0.5 * qd @ ((mass_matrix_ref(q + eps * e) - mass_matrix_ref(q - eps * e)) / (2 * eps)) @ qd
                      for e in np.eye(9)])
    return hdot @ qd - dt_dq + gravity_ref(q)


def force_error(H, e, ref):
    """Size of a generalized-force error e relative to ref in the metric
    that matters for the motion, the accelerations they cause (e^T H^-1 e):
    a base force and an ankle torque are then judged by their effect, not by
    their magnitudes in N and N.m."""
    return np.sqrt(e @ np.linalg.solve(H, e) / (ref @ np.linalg.solve(H, ref)))


def f32(x):
    return np.asarray(x, dtype=np.float32).astype(float)


def random_state(rng, base_z=(0.5, 1.5)):
    q = np.r_[rng.uniform(-1, 1), rng.uniform(*base_z), rng.uniform(-0.6, 0.6), rng.uniform(Q_MIN, Q_MAX)]
    qd = np.r_[rng.uniform(-1, 1, 2), rng.uniform(-2, 2), rng.uniform(-4, 4, 6)]
    return f32(q), f32(qd)


@pytest.fixture
def rng():
    return np.random.default_rng(20240)


@pytest.fixture(scope="module")
def lib(built):
    fbd.lib()
    return fbd


# ---------------------------------------------------------------- the firmware model alone

def test_firmware_nominal_model_is_the_plants(lib):
    m = lib.model()
    expect = {"base_mass_kg": 10.0, "thigh_mass_kg": 1.0, "thigh_len_m": 0.3, "shank_mass_kg": 1.0,
              "shank_len_m": 0.3, "foot_mass_kg": 1.0, "ankle_height_m": 0.04, "gravity_m_s2": G,
              "sole_heel_m": 0.05, "sole_toe_m": 0.05, "base_inertia_kgm2": INERTIA[0],
              "thigh_inertia_kgm2": I_ROD, "shank_inertia_kgm2": I_ROD, "foot_inertia_kgm2": I_FOOT}
    assert m == pytest.approx(expect, rel=1e-6)


def test_body_and_foot_poses(lib, rng):
    for _ in range(N_STATES):
        q, _ = random_state(rng)
        bodies, feet, _ = kinematics(q)
        np.testing.assert_allclose(lib.body_poses(q), bodies, rtol=0, atol=1e-6)
        for leg in (lib.LEFT, lib.RIGHT):
            np.testing.assert_allclose(lib.foot_pose(q, leg), feet[leg], rtol=0, atol=1e-6)


def test_mass_matrix_is_spd_and_gives_the_kinetic_energy(lib, rng):
    worst = 0.0
    for _ in range(N_STATES):
        q, qd = random_state(rng)
        H = lib.mass_matrix(q)
        assert np.array_equal(H, H.T)
        # The smallest eigenvalue is about a foot's inertia about its ankle.
        assert np.linalg.eigvalsh(H).min() > 5e-4
        ke = kinetic_energy(q, qd)
        worst = max(worst, abs(0.5 * qd @ H @ qd - ke) / ke)
        Hr = mass_matrix_ref(q)
        # Entry by entry, relative to sqrt(H_ii H_jj), so that the foot's
        # 1e-3 kg.m2 counts as much as the 16 kg.
        d = np.sqrt(np.diag(Hr))
        assert np.abs((H - Hr) / np.outer(d, d)).max() < 1e-5
    assert worst < 5e-6


def test_dynamics_do_not_depend_on_where_the_robot_is(lib, rng):
    q, qd = random_state(rng)
    far = q + np.r_[1000.0, -20.0, np.zeros(7)]
    qdd = rng.uniform(-5, 5, 9)
    assert np.array_equal(lib.mass_matrix(far), lib.mass_matrix(q))
    assert np.array_equal(lib.inverse_dynamics(far, qd, qdd), lib.inverse_dynamics(q, qd, qdd))
    assert np.array_equal(lib.foot_jacobian(far, lib.LEFT), lib.foot_jacobian(q, lib.LEFT))
    assert lib.foot_pose(far, lib.RIGHT)[0] == pytest.approx(1000.0 + lib.foot_pose(q, lib.RIGHT)[0], abs=1e-4)


def test_gravity_is_the_gradient_of_the_potential(lib, rng):
    for _ in range(N_STATES):
        q, qd = random_state(rng)
        g, gr = lib.gravity(q), gravity_ref(q)
        assert force_error(mass_matrix_ref(q), g - gr, gr) < 5e-6
        assert np.array_equal(lib.bias(q, np.zeros(9)), g)


def test_bias_is_lagranges(lib, rng):
    for _ in range(N_STATES):
        q, qd = random_state(rng)
        H, ref, b = mass_matrix_ref(q), bias_ref(q, qd), lib.bias(q, qd)
        assert force_error(H, b - ref, ref) < 5e-6
        # The velocity terms on their own, which gravity would otherwise dwarf.
        cor = ref - gravity_ref(q)
        assert force_error(H, b - lib.gravity(q) - cor, cor) < 5e-5


def test_inverse_dynamics_is_h_qdd_plus_bias(lib, rng):
    for _ in range(N_STATES):
        q, qd = random_state(rng)
        qdd = f32(np.r_[rng.uniform(-5, 5, 3), rng.uniform(-50, 50, 6)])
        w = f32(rng.uniform([-50, 0, -5] * 2, [50, 200, 5] * 2))
        # Newton-Euler against the Jacobian-built H and the same recursion's bias ...
        H, tau = lib.mass_matrix(q), lib.inverse_dynamics(q, qd, qdd)
        assert force_error(H, tau - (H @ qdd + lib.bias(q, qd)), tau) < 5e-6
        # ... and, with the feet's wrenches, against the reference model.
        Jf = jacobian(feet_of, q)   # (2, 3, 9)
        ref = mass_matrix_ref(q) @ qdd + bias_ref(q, qd) - Jf[0].T @ w[:3] - Jf[1].T @ w[3:]
        assert force_error(H, lib.inverse_dynamics(q, qd, qdd, w) - ref, ref) < 5e-6


def test_standing_still_on_one_foot_needs_nothing_from_outside(lib, rng):
    """Statics: with the ground wrench that carries the weight under the CoM,
    the base residual vanishes and each joint holds what lies beyond it."""
    for _ in range(N_STATES):
        q, _ = random_state(rng)
        bodies, feet, joints = kinematics(q)
        leg = int(rng.integers(2))
        ankle = feet[leg, :2]
        weight = MASS.sum() * G
        com_x = MASS @ bodies[:, 0] / MASS.sum()
        w = np.zeros(6)
        w[3 * leg:3 * leg + 3] = [0.0, weight, (ankle[0] - com_x) * weight]   # centre of pressure under the CoM
        w = f32(w)
        tau = lib.inverse_dynamics(q, np.zeros(9), np.zeros(9), w)
        assert np.abs(tau[:3]).max() < 2e-6 * weight
        # Each joint torque balances the moments about the joint of the
        # weights on its child side, and of the ground wrench if the stance
        # foot is among them.
        for j in range(6):
            side, link = divmod(j, 3)
            pivot = joints[side, link]
            moment = sum((bodies[i, 0] - pivot[0]) * MASS[i] * G for i in range(1 + 3 * side + link, 4 + 3 * side))
            if side == leg:
                fx, fz, my = w[3 * leg:3 * leg + 3]
                moment += (ankle[1] - pivot[1]) * fx - (ankle[0] - pivot[0]) * fz + my
            assert tau[3 + j] == pytest.approx(-moment, abs=2e-6 * weight)


def test_foot_jacobian_and_jdot_qd(lib, rng):
    for _ in range(N_STATES):
        q, qd = random_state(rng)
        J = jacobian(feet_of, q)
        eps = 1e-6

        def jqd(x):
            return ddt(feet_of, x, qd)
        jdot_qd = (jqd(q + eps * qd) - jqd(q - eps * qd)) / (2 * eps)
        for leg in (lib.LEFT, lib.RIGHT):
            np.testing.assert_allclose(lib.foot_jacobian(q, leg), J[leg], rtol=0, atol=1e-6)
            np.testing.assert_allclose(lib.foot_jdot_qd(q, qd, leg), jdot_qd[leg], rtol=0,
                                       atol=2e-6 * np.abs(jdot_qd[leg]).max())
    assert not np.any(lib.foot_jacobian(q, 2)) and not np.any(lib.foot_jdot_qd(q, qd, -1))


# ---------------------------------------------------------------- against the ODE plant

def probe(built, records, dt, warmup=60):
    exe = built.BUILD / "dyn-probe"
    if not exe.exists():
        pytest.fail(f"not built: {exe}; run 'make'")
    text = "\n".join(" ".join(repr(float(v)) for v in np.r_[q[:3], q[3:], qd[:3], qd[3:], tau])
                     for q, qd, tau in records)
    r = run([exe, "--dt", dt, "--warmup", warmup], input=text)
    assert r.returncode == 0, r.stderr
    out = [json.loads(line) for line in r.stdout.splitlines()]
    assert len(out) == len(records) and all(o["fz_max"] == 0 for o in out)   # really in the air
    return out


def air_records(rng, n, torques):
    """High above the pad. Hip and knee torques of a walking gait's size; the
    ankle's smaller, since the 1 kg foot alone takes them."""
    recs = []
    for _ in range(n):
        q, qd = random_state(rng, base_z=(1.9, 2.1))
        tau = rng.uniform([-20, -20, -2] * 2, [20, 20, 2] * 2) if torques else np.zeros(6)
        recs.append((q, qd, f32(tau)))
    return recs


def test_plant_set_state_places_the_reference_kinematics(built, rng):
    recs = air_records(rng, 10, torques=False)
    for (q, qd, _), o in zip(recs, probe(built, recs, 1e-5, warmup=0)):
        b = np.array(o["bodies"])
        np.testing.assert_allclose(b[:, :3], bodies_of(q), rtol=0, atol=1e-12)
        np.testing.assert_allclose(b[:, 3:], ddt(bodies_of, q, qd), rtol=0, atol=1e-12)


def _ode_errors(lib, out, recs):
    """Per record: the error of fbd's forward dynamics at the probed state,
    in the kinetic-energy metric, relative to the acceleration itself."""
    errs = []
    for o, (_, _, tau) in zip(out, recs):
        q, qd, qdd = (np.array(o[k]) for k in ("q", "qd", "qdd"))
        ref = lib.forward_dynamics(q, qd, tau)
        H = lib.mass_matrix(q)
        e = qdd - ref
        errs.append(np.sqrt(e @ H @ e / (ref @ H @ ref)))
    return np.array(errs)


@pytest.mark.parametrize("torques", [True, False], ids=["torques", "free_fall"])
def test_first_ode_step_sees_h_and_g_only(built, lib, rng, torques):
    """From an exactly consistent state ODE's first step has no centripetal
    constraint forces (sim/rig/dyn_probe.cpp): it matches H qdd = S^T tau - g
    and misses the model's C(q, qd) qd entirely. This checks H and g against
    ODE with the velocity terms out of the way, and the probe's reason for
    its warm-up. The residue, 4e-5 at 1e-5 s, grows as 1/dt (the hinges'
    slight softness seen over one step), hence the bound."""
    recs = air_records(rng, 20, torques)
    for o, (_, _, tau) in zip(probe(built, recs, 1e-5, warmup=0), recs):
        q, qd, qdd = (np.array(o[k]) for k in ("q", "qd", "qdd"))
        H = lib.mass_matrix(q)
        no_c = np.linalg.solve(H, np.r_[np.zeros(3), tau] - lib.gravity(q))
        c_part = lib.forward_dynamics(q, qd, tau) - no_c

        def size(e):
            return np.sqrt(e @ H @ e)
        assert size(qdd - no_c) < 2e-4 * size(no_c)
        if not torques:   # then C qd is the only thing that moves the joints
            assert size(qdd - no_c) < 1e-3 * size(c_part)


@pytest.mark.parametrize("torques", [True, False], ids=["torques", "free_fall"])
def test_forward_dynamics_matches_ode(built, lib, rng, torques):
    """Without torques the robot falls freely: gravity moves no joint, so
    the joint accelerations are C(q, qd) qd alone.

    ODE's step is first order and carries the hinge constraints' centripetal
    terms with a lag of a few steps (sim/rig/dyn_probe.cpp), so its
    acceleration is off by O(dt): at 1e-5 s up to 4e-5 of the acceleration,
    against a float32 floor near 1e-6. The test holds the error to 2e-4 at
    1e-5 s and shows that it is the step's: halving the step halves it."""
    recs = air_records(rng, 30, torques)
    e1 = _ode_errors(lib, probe(built, recs, 1e-5), recs)
    e2 = _ode_errors(lib, probe(built, recs, 5e-6), recs)
    assert e1.max() < 2e-4
    assert 0.35 < np.median(e2 / e1) < 0.65


def test_firmware_nominal_model_matches_the_plant_table(lib):
    """The two sides of the HIL setup keep their own copies of the robot's
    parameters; this holds them to the plant's own table (--list-params)."""
    from biped_hil.config.programs import plant_params
    table = plant_params()
    m = lib.model()
    shared = [k for k in m if k in table]
    assert len(shared) >= 10
    for k in shared:
        assert m[k] == pytest.approx(table[k]["default"], rel=1e-6), k
