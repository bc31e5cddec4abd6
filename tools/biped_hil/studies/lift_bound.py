"""The bound on any vertical-base compensator (docs/compensator.md, "The bound").

Given a recorded run without compensation, hold its horizontal demand
fixed (every body's x motion, the ground's horizontal force, the push) and
move the bodies above the stance foot up and down together by dz(t). The
true ZMP becomes, from the ZMP equation with those bodies' mass M_u,

    p(t) = (N0 p0 + M_u x_u dz'' - dz fx) / (N0 + M_u dz''),

N0, p0: the recorded vertical load and true ZMP (relative to the supporting
ankle); x_u: the moving bodies' centre of mass there; fx: the ground's
horizontal force on the robot. Within the compensator's own limits (its
stroke dz_min..dz_max, |dz''| <= zdd_max, the feet kept fz_min of load)
the lowest reachable peak of p over the push's single support is a linear
programme for each trial peak; a bisection finds it. Two versions:

- the bound: any profile, with foresight, from rest before the push;
- the causal bound: nothing before the ZMP first leaves the band, and no
  downward dz'' while it is past the boundary (the planned lift's rule).

Both leave out what the horizontal motion does in reply to a lift, so the
on-line compensator can only do worse. With knees=True the legs move as
their kinematics has them instead of with the base: the hip rises over a
fixed ankle (the stance foot on the ground, the swing foot on its path in
the world), so each thigh and shank moves by the knee's two-link geometry,
linearised about the recorded pose (dx_j = a_j dz, dz_j = b_j dz), and the
ZMP equation's terms m_j (g + z_j'') x_j - m_j x_j'' z_j carry that motion;
the links' rotation is left out (a small term beside their travel).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from ..config.foot import of_session
from ..judge.gait_metrics import ankle_xz
from ..judge.truth_judge import SWING_UNLOADED_N, read_truth

STEP_S = 0.002          # the profile's sample time
def node_limits() -> dict:
    """The compensator's limits, its rows' defaults (build/biped-fw --list-params)."""
    from ..config.programs import node_params
    return {k: node_params()[f"zmp_comp.{k}"]["default"] for k in ("dz_min_m", "dz_max_m", "zdd_max_m_s2", "fz_min_n")}
BODIES = ("base", "thigh_l", "shank_l", "thigh_r", "shank_r", "foot_l", "foot_r")


@dataclass
class Demand:
    """One push's single support, resampled at STEP_S, and how a lift dz
    changes its ZMP equation: the load by d_n @ dz, the moment by d_num @ dz."""
    t: "object"
    n0: "object"       # vertical load, N
    p0: "object"       # true ZMP relative to the supporting ankle, m
    xu: "object"       # the moving bodies' CoM there, m
    fx: "object"       # the ground's horizontal force on the robot, N
    mass_u_kg: float
    boundary_m: float
    toe_m: float
    d_n: "object" = None
    d_num: "object" = None


def _masses() -> dict:
    """The bodies' masses, the plant's own (Table 1; biped-sim --list-params)."""
    from ..config.programs import plant_params
    p = plant_params()
    return {b: p[f"{b}_mass_kg"]["default"] for b in ("base", "thigh", "shank", "foot")}


def demand(run_dir: Path, t0: float, t1: float, knees: bool = False) -> Demand:
    """The recorded run's demand over its single support within [t0, t1]
    (a run on the plant's own masses); knees: the legs move as the knee's
    geometry has them, not with the base."""
    import numpy as np
    import scipy.sparse as sp
    d = read_truth(run_dir / "truth.csv")
    foot = of_session(run_dir)
    mass = _masses()
    sel = (d["t"] >= t0) & (d["t"] <= t1)
    d = {k: v[sel] for k, v in d.items()}
    side = "l" if np.sum(d["fz_l"] > d["fz_r"]) * 2 > len(d["t"]) else "r"
    other = "r" if side == "l" else "l"
    single = d[f"fz_{other}"] < SWING_UNLOADED_N
    ankle = ankle_xz(d, side, foot)[0]
    moving = [b for b in BODIES if b != f"foot_{side}"]
    m = np.array([mass[b.split("_")[0]] for b in moving])
    xu = sum(mi * d[f"{b}_x"] for mi, b in zip(m, moving)) / m.sum() - ankle
    t = d["t"]
    grid = np.arange(t[0], t[-1], STEP_S)

    def at(v):
        return np.interp(grid, t, v)
    ss = at(single.astype(float)) > 0.999
    D = _second_difference(len(grid))
    fx = at(d["fx_l"] + d["fx_r"])
    if knees:
        d_n, d_num = _knee_response(d, foot, ankle, mass, at, D)
    else:
        d_n, d_num = m.sum() * D, sp.diags(m.sum() * at(xu)) @ D - sp.diags(fx)
    return Demand(t=grid, n0=at(d["fz_l"] + d["fz_r"]),
                  p0=np.where(ss, at(d["zmp_x_true"] - ankle), np.nan), xu=at(xu),
                  fx=fx, mass_u_kg=float(m.sum()),
                  boundary_m=foot.boundary_m, toe_m=foot.toe_m, d_n=d_n.tocsr(), d_num=d_num.tocsr())


def knee_xz(hip, ankle, thigh_m: float, shank_m: float):
    """The knee of a two-link leg from its hip and ankle (arrays of x, z),
    bent forwards, as the plant's legs are."""
    import numpy as np
    vx, vz = hip[0] - ankle[0], hip[1] - ankle[1]
    dist = np.hypot(vx, vz)
    ux, uz = vx / dist, vz / dist
    along = (shank_m ** 2 - thigh_m ** 2 + dist ** 2) / (2.0 * dist)   # from the ankle
    h = np.sqrt(np.maximum(shank_m ** 2 - along ** 2, 0.0))
    return ankle[0] + along * ux + h * uz, ankle[1] + along * uz - h * ux


def _knee_response(d: dict, foot, origin, mass: dict, at, D):
    """d_n, d_num of a lift that raises the hip over both fixed ankles; x
    relative to origin, the supporting ankle."""
    import numpy as np
    import scipy.sparse as sp
    from ..config.programs import plant_params
    pp = plant_params()
    g = pp["gravity_m_s2"]["default"]
    lt, ls = pp["thigh_len_m"]["default"], pp["shank_len_m"]["default"]
    eps = 1e-5
    d_n = mass["base"] * D
    push = d["push_fx"]
    d_num = sp.diags(at(mass["base"] * (d["base_x"] - origin))) @ D + sp.diags(at(push - mass["base"] * _rate(d, "base_vx")))
    for leg in ("l", "r"):
        ankle = ankle_xz(d, leg, foot)
        hip = (d["base_x"], d["base_z"])
        k0 = knee_xz(hip, ankle, lt, ls)
        k1 = knee_xz((hip[0], hip[1] + eps), ankle, lt, ls)
        kx, kz = (k1[0] - k0[0]) / eps, (k1[1] - k0[1]) / eps
        for body, a, b in ((f"thigh_{leg}", 0.5 * kx, 0.5 * (1.0 + kz)), (f"shank_{leg}", 0.5 * kx, 0.5 * kz)):
            mj = mass[body.split("_")[0]]
            x, z = at(d[f"{body}_x"] - origin), at(d[f"{body}_z"])
            xdd, zdd = at(_rate(d, f"{body}_vx")), at(_rate(d, f"{body}_vz"))
            Bj, Aj = D @ sp.diags(at(b)), D @ sp.diags(at(a))
            d_n = d_n + mj * Bj
            d_num = d_num + mj * (sp.diags(x) @ Bj + sp.diags((g + zdd) * at(a) - xdd * at(b)) - sp.diags(z) @ Aj)
    return d_n, d_num


def _rate(d: dict, key: str):
    import numpy as np
    return np.gradient(d[key], d["t"])


def _second_difference(n: int):
    import numpy as np
    import scipy.sparse as sp
    h2 = STEP_S * STEP_S
    main = np.full(n, -2.0 / h2)
    off = np.full(n - 1, 1.0 / h2)
    D = sp.diags([off, main, off], [-1, 0, 1], shape=(n, n), format="lil")
    D[0, :] = 0.0
    D[n - 1, :] = 0.0
    return D.tocsr()


def _feasible(dem: Demand, peak: float, causal: bool, limits: dict):
    """A profile that keeps p <= peak, or None."""
    import numpy as np
    import scipy.sparse as sp
    from scipy.optimize import linprog
    n = len(dem.t)
    D = _second_difference(n)
    rows, rhs = [], []
    judged = ~np.isnan(dem.p0)
    # p <= peak:  (d_num - peak d_n) dz <= peak N0 - N0 p0
    lhs = (dem.d_num - peak * dem.d_n).tocsr()
    for k in np.flatnonzero(judged):
        rows.append(lhs[k])
        rhs.append(peak * dem.n0[k] - dem.n0[k] * dem.p0[k])
    # the load: N0 + d_n dz >= fz_min, and the base's |dz''| <= zdd_max
    rows.append(-dem.d_n)
    rhs.extend(dem.n0 - limits["fz_min_n"])
    rows.append(D)
    rhs.extend(np.full(n, limits["zdd_max_m_s2"]))
    rows.append(-D)
    rhs.extend(np.full(n, limits["zdd_max_m_s2"]))
    lo = np.full(n, limits["dz_min_m"])
    hi = np.full(n, limits["dz_max_m"])
    lo[:2] = hi[:2] = 0.0            # from rest
    if causal:
        outside = np.nan_to_num(dem.p0, nan=-1.0) > dem.boundary_m
        first = np.flatnonzero(outside)
        start = first[0] if len(first) else n
        lo[:start + 1] = hi[:start + 1] = 0.0
        for k in np.flatnonzero(outside[1:-1]) + 1:      # no braking while past the boundary
            rows.append(-D[k])
            rhs.append(0.0)
    A = sp.vstack(rows).tocsr()
    res = linprog(np.zeros(n), A_ub=A, b_ub=np.array(rhs), bounds=list(zip(lo, hi)), method="highs")
    return res.x if res.status == 0 else None


def bound(dem: Demand, causal: bool = False, limits: dict | None = None, tol_m: float = 1e-4):
    """(lowest peak, its profile dz) by bisection on the peak."""
    import numpy as np
    lim = {**node_limits(), **(limits or {})}
    hi = float(np.nanmax(dem.p0))
    lo = hi - 0.05
    best = np.zeros(len(dem.t))
    while hi - lo > tol_m:
        mid = 0.5 * (lo + hi)
        x = _feasible(dem, mid, causal, lim)
        if x is None:
            lo = mid
        else:
            hi, best = mid, x
    return hi, best


def model_error_m(dem: Demand, off_dir: Path, on_dir: Path) -> float:
    """How well the model dem (of the run in off_dir) predicts a compensated
    twin from it: the rms, over the single support, of the predicted true
    ZMP for the lift the run in on_dir made, against that run's own."""
    import numpy as np
    a, b = read_truth(off_dir / "truth.csv"), read_truth(on_dir / "truth.csv")
    dz = np.interp(dem.t, a["t"], b["base_z"] - a["base_z"])
    predicted = (dem.n0 * dem.p0 + dem.d_num @ dz) / (dem.n0 + dem.d_n @ dz)
    actual = dem.p0 + np.interp(dem.t, a["t"], b["zmp_x_true"] - a["zmp_x_true"])
    sel = ~np.isnan(dem.p0)
    return float(np.sqrt(np.mean((predicted - actual)[sel] ** 2)))
