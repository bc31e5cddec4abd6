"""The firmware's gait planner (firmware/core/gait.c) against
references that do not share its algorithm:

- the LIPM (no swing mass) against the closed form x0 cosh(wt) + v0/w sinh(wt);
- the GCIPM against a float64 RK4 integration of x'' = w^2 (x - p) + u(t),
  with u computed here from the planner's swing-leg mass point, and that
  mass point against the lumping docs/gait.md states (from the swing
  ankle and the footholds);
- the two-mass ZMP of the plan, computed here, at the support ankle;
- continuity by one-sided limits at every phase boundary, derivatives by
  finite differences of the positions;
- the schedule, the footholds' reach, the swing foot's ends and clearance,
  and the touchdown detector's hysteresis.

The planner computes in float32, so the bounds are float32's: positions to
about 1e-7 of the 1.3 m walked."""
import math

import numpy as np
import pytest

from bindings import gait

DT = 1e-3


@pytest.fixture(scope="module")
def plan(built):
    return gait.Plan()


@pytest.fixture(scope="module")
def walk(plan):
    t = np.arange(0.0, plan.info["t_end"] + 0.3, DT)
    return plan.eval(t)


def ss_kind(plan, k):
    n = plan.params["n_steps"]
    return "first" if k == 1 else ("last" if k == n else "middle")


def ss_times(plan, k, step=DT):
    """Times inside single support k, nudged off its ends (float32 t at a
    boundary may land on either side)."""
    t0, T = plan.ss_start(k), plan.params["t_ss_s"]
    tau = np.arange(0.0, T + step / 2, step)
    return t0 + np.clip(tau, 2e-6, T - 2e-6)


def omega(plan):
    return math.sqrt(plan.params["gravity_m_s2"] / plan.params["base_z_m"])


def support_x(plan, k):
    return plan.foothold(k - 1)


# ---------------------------------------------------------------- the pendulum

@pytest.mark.parametrize("t_ss, z0", [(0.55, 0.58), (1.0, 0.4), (0.2, 0.7)])
def test_lipm_is_the_cosh_sinh_solution(built, t_ss, z0):
    """Swing mass 0: u vanishes and every single support is the LIPM from its
    own start state, x - p = y0 cosh(w tau) + v0/w sinh(w tau); also at the
    ends of the parameter ranges (w T / 2 from 0.41 to 2.5), where the
    power series needs its most terms."""
    pl = gait.Plan(swing_mass_kg=0.0, t_ss_s=t_ss, base_z_m=z0)
    assert pl.flags == 0
    w = omega(pl)
    worst_x = worst_v = worst_a = 0.0
    for k in range(1, pl.params["n_steps"] + 1):
        r = pl.eval(ss_times(pl, k))
        assert np.all(r["segment"] == gait.SEG_SS) and np.all(r["u"] == 0.0)
        y0, v0, _ = pl.ss[ss_kind(pl, k)]["start"]
        tau = r["phase_time"]
        p = support_x(pl, k)
        x = p + y0 * np.cosh(w * tau) + v0 / w * np.sinh(w * tau)
        v = y0 * w * np.sinh(w * tau) + v0 * np.cosh(w * tau)
        worst_x = max(worst_x, np.abs(r["base_x"] - x).max())
        worst_v = max(worst_v, np.abs(r["base_xd"] - v).max())
        worst_a = max(worst_a, np.abs(r["base_xdd"] - w * w * (x - p)).max())
    print(f"LIPM T = {t_ss} s, z0 = {z0} m: |x - closed form| {worst_x:.2e} m, |v| {worst_v:.2e} m/s, |a - w^2 (x - p)| {worst_a:.2e} m/s^2")
    assert worst_x < 5e-7 and worst_v < 2e-6 and worst_a < 1e-5


def swing_u(plan, r):
    """The GCIPM forcing u (gait.h) from the planner's swing-leg mass point."""
    p = plan.params
    k = p["swing_mass_kg"] / (p["base_mass_kg"] * p["base_z_m"])
    return k * ((r["scom_zdd"] + p["gravity_m_s2"]) * (r["scom_x"] - r["support_x"]) - r["scom_xdd"] * r["scom_z"])


# docs/plant.md, restated: 0.3 m thigh and shank with their CoMs at their
# middles, the foot's 2 cm below the ankle, 1 kg each.
L_LINK = 0.3
FOOT_COM_BELOW_ANKLE = 0.02


def test_swing_mass_point_is_the_documented_lumping(plan):
    """On the hip-ankle line at swing_com_ratio from the hip, swing_com_dx
    ahead of it (the knee's bend) and swing_com_dz below (the foot's CoM);
    the hip moving linearly from the midpoint of the support and lift-off
    footholds to that of the support and landing footholds."""
    p = plan.params
    r_, dx, dz, z0 = p["swing_com_ratio"], p["swing_com_dx_m"], p["swing_com_dz_m"], p["base_z_m"]
    leg = z0 - plan.info["foothold_z"]
    assert r_ == pytest.approx(2.0 / 3.0, abs=1e-6) and dz == pytest.approx(-FOOT_COM_BELOW_ANKLE / 3, abs=1e-6)
    assert dx == pytest.approx(math.sqrt(L_LINK ** 2 - leg ** 2 / 4) / 3, abs=1e-6)
    worst_pos = worst_acc = 0.0
    for k in range(1, p["n_steps"] + 1):
        r = plan.eval(ss_times(plan, k))
        sw = r["swing_leg"][0]
        foot = "foot_r" if sw == gait.RIGHT else "foot_l"
        ps, a, b = support_x(plan, k), r["liftoff_x"][0], r["foothold_r" if sw == gait.RIGHT else "foothold_l"][0]
        s = r["phase_time"] / p["t_ss_s"]
        hip = (a + ps) / 2 + ((b + ps) / 2 - (a + ps) / 2) * s
        xs = r_ * r[f"{foot}_x"] + (1 - r_) * hip + dx
        zs = r_ * r[f"{foot}_z"] + (1 - r_) * z0 + dz
        worst_pos = max(worst_pos, np.abs(r["scom_x"] - xs).max(), np.abs(r["scom_z"] - zs).max())
        worst_acc = max(worst_acc, np.abs(r["scom_xdd"] - r_ * r[f"{foot}_xdd"]).max(),
                        np.abs(r["scom_zdd"] - r_ * r[f"{foot}_zdd"]).max())
        assert np.allclose(r["u"], swing_u(plan, r), rtol=0, atol=2e-6)
    print(f"mass point against the lumping: position {worst_pos:.1e} m, acceleration {worst_acc:.1e} m/s^2")
    assert worst_pos < 3e-7 and worst_acc < 5e-6


def leg_com_by_ik(hip_x, hip_z, ankle_x, ankle_z):
    """The swing leg's CoM for a level foot, the knee bent forward."""
    dx, dz = ankle_x - hip_x, ankle_z - hip_z
    d = np.hypot(dx, dz)
    e = np.sqrt(L_LINK ** 2 - d ** 2 / 4)
    knee_x, knee_z = hip_x + dx / 2 - e * dz / d, hip_z + dz / 2 + e * dx / d
    cx = (0.5 * (hip_x + knee_x) + 0.5 * (knee_x + ankle_x) + ankle_x) / 3
    cz = (0.5 * (hip_z + knee_z) + 0.5 * (knee_z + ankle_z) + ankle_z - FOOT_COM_BELOW_ANKLE) / 3
    return cx, cz


def test_swing_mass_point_is_near_the_legs_true_com(plan):
    """How good the lumping is: against the swing leg's CoM from the inverse
    kinematics of the planned base and ankle."""
    ex, ez = [], []
    for k in range(1, plan.params["n_steps"] + 1):
        r = plan.eval(ss_times(plan, k))
        foot = "foot_r" if r["swing_leg"][0] == gait.RIGHT else "foot_l"
        cx, cz = leg_com_by_ik(r["base_x"], r["base_z"], r[f"{foot}_x"], r[f"{foot}_z"])
        ex.append(r["scom_x"] - cx)
        ez.append(r["scom_z"] - cz)
    ex, ez = np.concatenate(ex), np.concatenate(ez)
    print(f"lumped mass point - IK leg CoM: x {ex.min() * 1e3:+.1f}..{ex.max() * 1e3:+.1f} mm, "
          f"z {ez.min() * 1e3:+.1f}..{ez.max() * 1e3:+.1f} mm")
    assert np.abs(ex).max() < 0.015 and np.abs(ez).max() < 0.012


def rk4(f, tau, x0, v0):
    """x'' = f(j, x) from (x0, v0) at tau[0]; f is known at every node of
    tau, a grid of full steps (even j) and their midpoints (odd j)."""
    xs, vs = [x0], [v0]
    x, v = x0, v0
    for i in range(0, len(tau) - 2, 2):
        h = tau[i + 2] - tau[i]
        a1 = f(i, x)
        a2 = f(i + 1, x + 0.5 * h * v)
        a3 = f(i + 1, x + 0.5 * h * v + 0.25 * h * h * a1)
        a4 = f(i + 2, x + h * v + 0.5 * h * h * a2)
        x, v = x + h * v + h * h / 6 * (a1 + a2 + a3), v + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)
        xs.append(x)
        vs.append(v)
    return np.array(xs), np.array(vs)


def test_gcipm_matches_numerical_integration(plan):
    """Each kind of single support (first, middle, last) against RK4 in
    float64 of x'' = w^2 (x - p) + u(t), u from the planner's swing path,
    from the planner's state at the first sample of the step, on the times
    the planner reports it used (float32 t is up to 5e-7 s off nominal,
    which would cost 1.5e-7 m)."""
    w = omega(plan)
    h = 1e-3
    n = plan.params["n_steps"]
    report = []
    for k in (1, 2, 5, n):
        r = plan.eval(ss_times(plan, k, step=h / 2))
        assert np.all(r["segment"] == gait.SEG_SS) and len(r["t"]) % 2 == 1
        u = swing_u(plan, r)
        p = support_x(plan, k)
        x, v = rk4(lambda j, y: w * w * y + u[j], r["phase_time"], r["base_x"][0] - p, r["base_xd"][0])
        err_x = np.abs(r["base_x"][::2] - (p + x)).max()
        err_v = np.abs(r["base_xd"][::2] - v).max()
        report.append((k, err_x, err_v, np.abs(u).max()))
        assert err_x < 5e-7 and err_v < 2e-6, (k, err_x, err_v)
    for k, ex, ev, um in report:
        print(f"GCIPM step {k}: |x - RK4| {ex:.2e} m, |v - RK4| {ev:.2e} m/s (|u| up to {um:.2f} m/s^2)")
    # the plan's own start state is where the first sample's came from
    for k in (1, 2, n):
        y0, v0, a0 = plan.ss[ss_kind(plan, k)]["start"]
        r = plan.eval([plan.ss_start(k) + 2e-6])
        tau = r["phase_time"][0]
        assert r["base_x"][0] - support_x(plan, k) == pytest.approx(y0 + v0 * tau, abs=3e-7)


def test_planned_zmp_is_the_support_ankle(plan, walk):
    """The two-mass ZMP of the plan (m0 at the base, m_s at the swing mass
    point, heights above the ground) sits at the support ankle throughout
    single support: the GCIPM's defining property."""
    p = plan.params
    m0, ms, g, z0 = p["base_mass_kg"], p["swing_mass_kg"], p["gravity_m_s2"], p["base_z_m"]
    r = walk
    ss = r["segment"] == gait.SEG_SS
    num = m0 * (g * r["base_x"] - r["base_xdd"] * z0) + ms * ((r["scom_zdd"] + g) * r["scom_x"]
                                                             - r["scom_xdd"] * r["scom_z"])
    den = m0 * g + ms * (r["scom_zdd"] + g)
    err = np.abs(num / den - r["support_x"])[ss].max()
    print(f"two-mass ZMP - support ankle in single support: {err:.2e} m")
    assert err < 2e-6


def test_steady_steps_are_periodic_and_symmetric(plan):
    """Middle steps: the two masses' CoM passes over the support ankle at mid
    step, the speed is the same at both ends of the step (symmetric, so the
    double supports neither brake nor push), and every middle step is the
    same motion relative to its ankle."""
    n, T = plan.params["n_steps"], plan.params["t_ss_s"]
    m0, ms = plan.params["base_mass_kg"], plan.params["swing_mass_kg"]
    st = plan.ss["middle"]
    assert st["start"][1] == pytest.approx(st["end"][1], abs=3e-3)
    ref = None
    for k in range(2, n):
        r = plan.eval(plan.ss_start(k) + np.array([T / 2, 0.1, 0.3, 0.5]))
        p = support_x(plan, k)
        com = (m0 * (r["base_x"][0] - p) + ms * (r["scom_x"][0] - p)) / (m0 + ms)
        assert abs(com) < 5e-7, (k, com)
        rel = np.r_[r["base_x"] - p, r["base_xd"]]
        if ref is None:
            ref = rel
        assert np.abs(rel - ref).max() < 1e-6, k
    mid = plan.eval(plan.ss_start(3) + T / 2)
    print(f"steady step: base from p {st['start'][0] * 1e3:+.1f} mm at {st['start'][1]:.3f} m/s "
          f"to p {st['end'][0] * 1e3:+.1f} mm at {st['end'][1]:.3f} m/s, "
          f"p {(mid['base_x'][0] - support_x(plan, 3)) * 1e3:+.1f} mm at {mid['base_xd'][0]:.3f} m/s at mid step")


def test_without_the_knee_offset_the_step_is_odd_about_its_middle(built):
    """With the mass point on the hip-ankle line u is odd about mid step, and
    the base itself passes over the ankle, from p - d to p + d."""
    pl = gait.Plan(swing_com_dx_m=0.0)
    st = pl.ss["middle"]
    assert st["start"][0] == pytest.approx(-st["end"][0], abs=2e-7)
    assert st["start"][1] == pytest.approx(st["end"][1], abs=1e-6)
    assert st["start"][2] == pytest.approx(-st["end"][2], abs=1e-5)
    r = pl.eval(pl.ss_start(3) + pl.params["t_ss_s"] / 2)
    assert abs(r["base_x"][0] - support_x(pl, 3)) < 5e-7


# ---------------------------------------------------------------- continuity

def boundaries(plan):
    p = plan.params
    b = [p["t_init_s"]]
    for k in range(1, p["n_steps"] + 1):
        b += [plan.ss_start(k), plan.ss_start(k) + p["t_ss_s"]]
    b += [plan.info["t_end"]]
    return sorted(set(round(x, 6) for x in b))


def test_base_is_continuous_across_every_boundary(plan):
    """One-sided limits 20 us either side: position and velocity jump only
    by their rates over the gap (float32 bounds), and so does the
    acceleration: the double supports match it too."""
    eps = 2e-5
    worst = np.zeros(3)
    for tb in boundaries(plan):
        r = plan.eval([tb - eps, tb + eps])
        gap = r["t"][1] - r["t"][0]
        for i, (q, dq) in enumerate((("base_x", "base_xd"), ("base_xd", "base_xdd"))):
            jump = abs(r[q][1] - r[q][0] - 0.5 * (r[dq][0] + r[dq][1]) * gap)
            worst[i] = max(worst[i], jump)
        worst[2] = max(worst[2], abs(r["base_xdd"][1] - r["base_xdd"][0]))
        for q in ("base_z", "base_zd"):
            assert abs(r[q][1] - r[q][0]) < 1e-5, (tb, q)
    print(f"jumps at {len(boundaries(plan))} boundaries: x {worst[0]:.1e} m, v {worst[1]:.1e} m/s, "
          f"a {worst[2]:.1e} m/s^2")
    assert worst[0] < 5e-7 and worst[1] < 5e-6 and worst[2] < 2e-3


def test_derivatives_are_derivatives_and_bounded(plan, walk):
    """Central differences of every planned position give its velocity, and
    of the velocity its acceleration, over the whole walk; accelerations
    stay within a walking robot's means."""
    r = walk
    t = r["t"]          # the float32 times the planner saw (9.5e-7 s apart from nominal at 8 s)
    h2 = t[2:] - t[:-2]
    seg = r["segment"]
    # away from phase changes: across them the jerk steps and a central
    # difference is off by jerk * dt / 4
    # (test_base_is_continuous_across_every_boundary judges them)
    smooth = (seg[2:] == seg[:-2]) & (seg[1:-1] == seg[:-2])
    worst_v = worst_a = 0.0
    for pre in ("base_", "foot_l_", "foot_r_"):
        for ax in ("x", "z"):
            q, qd, qdd = r[pre + ax], r[pre + ax + "d"], r[pre + ax + "dd"]
            # float32 positions near 1.3 m are 1.2e-7 m apart: 1e-4 m/s over 2 ms
            ev = np.abs((q[2:] - q[:-2]) / h2 - qd[1:-1]).max()
            ea = np.abs((qd[2:] - qd[:-2]) / h2 - qdd[1:-1])
            worst_v = max(worst_v, ev)
            worst_a = max(worst_a, ea[smooth].max())
            assert ev < 3e-4 and ea.max() < 3e-2 and ea[smooth].max() < 2e-3, (pre + ax, ev, ea.max())
    print(f"finite differences: velocity {worst_v:.1e} m/s, acceleration {worst_a:.1e} m/s^2 within phases")
    for pre in ("base_", "foot_l_", "foot_r_"):
        assert np.all(r[pre + "pitch"] == 0) and np.all(r[pre + "pitchd"] == 0) and np.all(r[pre + "pitchdd"] == 0)
    amax, azmax = np.abs(r["base_xdd"]).max(), np.abs(r["base_zdd"]).max()
    print(f"base |x''| <= {amax:.2f} m/s^2, |z''| <= {azmax:.2f} m/s^2; "
          f"swing |x''| <= {max(np.abs(r['foot_l_xdd']).max(), np.abs(r['foot_r_xdd']).max()):.2f} m/s^2")
    assert amax < 1.5 and azmax < 0.3


# ---------------------------------------------------------------- swing feet

def test_swing_foot_ends_at_rest_with_the_planned_clearance(plan):
    p = plan.params
    surface = p["ankle_height_m"] + p["pad_thickness_m"]
    assert plan.info["foothold_z"] == pytest.approx(surface - p["touchdown_depth_m"], abs=1e-7)
    T = p["t_ss_s"]
    for k in range(1, p["n_steps"] + 1):
        t0 = plan.ss_start(k)
        r = plan.eval(t0 + np.array([1e-6, T - 1e-6]))
        mid = plan.eval(t0 + np.linspace(0.0, T, 2001)[1:-1])
        sw = r["swing_leg"][0]
        assert sw == (gait.RIGHT if k % 2 else gait.LEFT) and np.all(mid["swing_leg"] == sw)
        f = "foot_r" if sw == gait.RIGHT else "foot_l"
        other = "foot_l" if sw == gait.RIGHT else "foot_r"
        # lift-off at the previous foothold, touchdown at the planned one, at rest at both ends
        assert r[f"{f}_x"][0] == pytest.approx(plan.foothold(k - 2), abs=1e-6)
        assert r[f"{f}_x"][1] == pytest.approx(plan.foothold(k), abs=1e-6)
        assert np.abs(r[f"{f}_z"] - plan.info["foothold_z"]).max() < 1e-6
        for q in ("xd", "zd"):
            assert np.abs(r[f"{f}_{q}"]).max() < 1e-4
        for q in ("xdd", "zdd"):
            assert np.abs(r[f"{f}_{q}"]).max() < 0.02
        # the sole clears the pad surface by the clearance at mid swing
        peak = mid[f"{f}_z"].max() - p["ankle_height_m"] - p["pad_thickness_m"]
        assert peak == pytest.approx(p["clearance_m"], abs=1e-6)
        assert np.all(np.diff(mid[f"{f}_x"]) >= -1e-7)   # never backwards
        # the support foot stands still at the support ankle
        assert np.all(mid[f"{other}_x"] == support_x(plan, k)) and np.all(mid[f"{other}_xd"] == 0)
        assert np.all(mid["support_x"] == support_x(plan, k))


# ---------------------------------------------------------------- schedule

def test_schedule_push_window_steps_and_distance(plan, walk):
    p = plan.params
    # right foot first, alternating, with double supports between
    for k in range(1, p["n_steps"] + 1):
        r = plan.eval(plan.ss_start(k) + 0.01)
        assert r["support"][0] == (gait.SUPPORT_LEFT if k % 2 else gait.SUPPORT_RIGHT) and r["step"][0] == k
    # the paper's push window, with 0.1 s margin either side, inside one single support
    t = np.arange(1.7, 2.1 + 1e-9, 1e-3)
    r = plan.eval(t)
    assert np.all(r["segment"] == gait.SEG_SS) and len(set(r["step"])) == 1
    k = r["step"][0]
    before, after = 1.8 - plan.ss_start(k), plan.ss_start(k) + p["t_ss_s"] - 2.0
    r10 = plan.eval([0.0, 10.0])
    dist = r10["base_x"][1] - r10["base_x"][0]
    ds_share = p["t_ds_s"] / (p["t_ss_s"] + p["t_ds_s"])
    print(f"push 1.8-2.0 s in SS_{k} [{plan.ss_start(k):.2f}, {plan.ss_start(k) + p['t_ss_s']:.2f}) s: "
          f"{before:.2f} s before, {after:.2f} s after; in 10 s {r10['steps_done'][1]} steps, {dist:.2f} m; "
          f"double support {ds_share:.1%} of a step")
    assert before >= 0.1 and after >= 0.1
    assert r10["steps_done"][1] >= 10 and dist >= 1.0


@pytest.mark.parametrize("n", [0, 1, 2, 3, 4])
def test_short_walks_end_at_rest_feet_together(built, n):
    """Any number of steps ends in the final double support with the base at
    rest over the feet (at the starting offset), feet side by side."""
    pl = gait.Plan(n_steps=n, base_x_start_m=-0.01)
    assert pl.flags == 0
    t = np.arange(0.0, pl.info["t_end"] + 0.5, DT)
    r = pl.eval(t)
    assert r["step"].max() == n and r["steps_done"][-1] == n and r["done"][-1] == 1
    assert set(np.unique(r["segment"])) <= {gait.SEG_INIT, gait.SEG_SS, gait.SEG_DS, gait.SEG_FINAL, gait.SEG_DONE}
    last = r["segment"] == gait.SEG_DONE
    assert np.all(r["foothold_l"][last] == r["foothold_r"][last])
    assert r["base_x"][-1] == pytest.approx(r["foothold_l"][-1] - 0.01, abs=1e-6)
    assert r["base_x"][0] == pytest.approx(-0.01, abs=1e-7)
    for q in ("base_xd", "base_xdd", "base_zd", "base_zdd"):
        assert abs(r[q][0]) < 1e-6 and np.abs(r[q][last]).max() < 1e-6
    assert r["foothold_l"][-1] == pytest.approx(max(n - 1, 0) * pl.params["step_len_m"], abs=1e-6)
    # the same continuity as the full walk, by finite differences
    assert np.abs((r["base_x"][2:] - r["base_x"][:-2]) / (2 * DT) - r["base_xd"][1:-1]).max() < 2e-4
    assert np.abs((r["base_xd"][2:] - r["base_xd"][:-2]) / (2 * DT) - r["base_xdd"][1:-1]).max() < 2e-2


def test_base_lowers_from_standing_to_z0_in_the_initial_double_support(plan, walk):
    p = plan.params
    r = walk
    init = r["segment"] == gait.SEG_INIT
    assert r["base_z"][0] == pytest.approx(p["base_z_start_m"], abs=1e-7)
    assert np.all(np.diff(r["base_z"][init]) <= 0)
    assert np.all(r["base_z"][~init] == np.float32(p["base_z_m"]))
    assert np.all(r["support"][init] == gait.SUPPORT_BOTH)


def test_every_planned_ankle_is_within_reach(plan, walk):
    """Hip (the base) to each planned ankle below 0.59 m of the 0.6 m leg,
    at every instant and at every touchdown."""
    r = walk
    d = [np.hypot(r["base_x"] - r[f"{f}_x"], r["base_z"] - r[f"{f}_z"]) for f in ("foot_l", "foot_r")]
    dmax, dmin = max(x.max() for x in d), min(x.min() for x in d)
    print(f"hip-ankle distance {dmin:.3f}..{dmax:.3f} m")
    assert dmax < 0.59 and dmin > 0.45
    for k in range(1, plan.params["n_steps"] + 1):
        rt = plan.eval(plan.ss_start(k) + plan.params["t_ss_s"] - 1e-6)
        assert math.hypot(rt["base_x"][0] - plan.foothold(k), rt["base_z"][0] - plan.info["foothold_z"]) < 0.59


def test_out_of_range_parameters_are_clamped_and_flagged(built):
    pl = gait.Plan(t_ss_s=5.0, base_z_m=0.1, n_steps=-3)
    assert pl.flags & gait.PLAN_CLAMPED
    assert pl.params["t_ss_s"] == pytest.approx(1.0) and pl.params["base_z_m"] == pytest.approx(0.4)
    assert pl.params["n_steps"] == 0
    r = pl.eval([float("nan"), -1.0, 1e9])
    assert np.all(np.isfinite(r["base_x"])) and r["done"][2] == 1
    assert gait.Plan().flags == 0


# ---------------------------------------------------------------- touchdown

def test_touchdown_detector_hysteresis(built):
    d = gait.contact_defaults()
    assert d == {"on_n": 20.0, "off_n": 5.0, "on_cycles": 2, "off_cycles": 1}
    nan = float("nan")
    fz = [0, 15, 25, 15, 25, 25, 25, 10, 6, 19, 4, 30, nan, 30, 30, 12, 3]
    state, event = gait.contact_run(fz)
    assert list(state) == [0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 0, 0, 0, 0, 1, 1, 0]
    assert list(np.flatnonzero(event == gait.CONTACT_TOUCHDOWN)) == [5, 14]   # 2nd sample above 20 N; NaN restarts
    assert list(np.flatnonzero(event == gait.CONTACT_LIFTOFF)) == [10, 16]    # first sample below 5 N
    # between the thresholds the state holds either way
    assert list(gait.contact_run([10] * 5)[0]) == [0] * 5
    assert list(gait.contact_run([10] * 5, in_contact=True)[0]) == [1] * 5
    # debounced lift-off
    state, event = gait.contact_run([50, 2, 2, 50, 2, 2, 2], in_contact=True, off_cycles=3)
    assert list(state) == [1, 1, 1, 1, 1, 1, 0] and event[6] == gait.CONTACT_LIFTOFF


@pytest.mark.parametrize("n_steps", [0, 1, 2, 3, 12])
def test_the_plan_in_two_parts_is_the_plan_to_the_bit(built, n_steps):
    """The node prepares the plan a cycle before the walk, with the
    configuration's start fields (which prepare must ignore: poisoned
    here), and places it where the robot stands when the walk starts: the
    same reference as one gait_plan from that start, in every bit. (That
    the split kept the solver's numbers is the byte-identical node output
    before and after it, not this test.)"""
    start = dict(base_x_start_m=0.0123, base_z_start_m=0.571, foot_x_start_m=-0.0087, n_steps=n_steps)
    whole, split = gait.Plan(**start), gait.Plan(split=True, **start)
    assert split.flags == whole.flags and split.params == whole.params
    t = np.linspace(0.0, whole.info["t_end"] + 0.5, 4001)
    a, b = whole.eval(t), split.eval(t)
    for f in gait.EVAL_FIELDS:
        assert np.array_equal(a[f], b[f]), f
