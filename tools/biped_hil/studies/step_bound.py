"""The stepping bound: the largest push (or pull) at the base, at a given
onset, that a linear inverted pendulum could recover from in one step,
within the node's own stepping limits (docs/recovery.md, "The stepping
bound"). The sweep puts it beside each measured margin.

The pendulum: the whole robot's mass M (the plant's links) at the height
whose frequency is the node's omega, its divergent component of motion
(DCM) xi = x + v/omega, obeying xi' = omega (xi - p) + a/omega under the
centre of pressure p and the push's acceleration a = F/M.

Before the push, the walk's nominal state: the periodic pendulum gait of
the plan's step length, one step per step period, the stance foot
changing in the middle of each double support. From the onset on:

- the stance foot's centre of pressure is held at its edge (the toe for
  a push, the heel for a pull): the most that foot can brake;
- the swing foot is where the plan has it at the onset (one step behind
  the stance ankle until its lift-off, then evenly to one step ahead over
  the single support) and lands at any time after the onset, anywhere it
  reaches by then at the swing's speed limit, within the legs' reach
  (step_adjust's swing_speed_max_m_s, step_max_m, step_min_m);
- recovered: once the push is over and the foot has landed, the DCM lies
  within the new foot's reach of the centre of pressure (sole_ahead_m,
  sole_behind_m), where it can be held without another step.

The DCM is linear in F, so each landing time gives its largest force in
closed form; the bound is the best landing time ("with step timing"), and
the plan's own landing time gives capture-point placement alone. It
leaves out the double support, the legs' mass and swing, the vertical
motion and the trunk: a bound to measure against, not a prediction.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

LAND_STEP_S = 0.001         # the landing times tried, from the onset on
LAND_SPAN_S = 1.0           # ... for this long


@dataclass(frozen=True)
class Limits:
    first_ss_s: float       # session time of the walk's first single support
    mass_kg: float
    omega_rad_s: float
    step_len_m: float
    ss_s: float
    ds_s: float
    sole_ahead_m: float
    sole_behind_m: float
    step_max_m: float
    step_min_m: float
    swing_speed_m_s: float
    touchdown_lead_s: float

    @classmethod
    def of_node(cls, first_ss_s: float) -> "Limits":
        """The node's and the plant's defaults (--list-params of each)."""
        from ..config.programs import node_params, plant_params
        n = {k: v["default"] for k, v in node_params().items()}
        p = {k: v["default"] for k, v in plant_params().items()}
        mass = p["base_mass_kg"] + 2 * (p["thigh_mass_kg"] + p["shank_mass_kg"] + p["foot_mass_kg"])
        sa = "step_adjust."
        return cls(first_ss_s, mass, n[sa + "omega_rad_s"], n["gait.step_len_m"], n["gait.t_ss_s"], n["gait.t_ds_s"],
                   n[sa + "sole_ahead_m"], n[sa + "sole_behind_m"], n[sa + "step_max_m"], n[sa + "step_min_m"],
                   n[sa + "swing_speed_max_m_s"], n[sa + "touchdown_lead_s"])


@dataclass(frozen=True)
class Bound:
    force_n: float          # the largest force recovered, N (its size: a pull's too)
    land_s: float           # the landing time that recovers it, session time
    land_m: float           # ... and place, from the stance ankle
    placement_n: float      # the largest with the plan's own landing time


def _lift_off(onset_s: float, lim: Limits) -> float:
    """The lift-off of the swing that can still step: the single support
    whose step has not landed yet at the onset."""
    step = lim.ss_s + lim.ds_s
    k = math.floor((onset_s - lim.first_ss_s + lim.ds_s) / step)
    return lim.first_ss_s + k * step


def _nominal_xi(onset_s: float, lift_s: float, lim: Limits) -> float:
    """The DCM at the onset in the periodic gait, from the stance ankle."""
    w, period, half = lim.omega_rad_s, lim.ss_s + lim.ds_s, lim.step_len_m / 2
    tau = onset_s - (lift_s - lim.ds_s / 2) - period / 2
    x = half * math.sinh(w * tau) / math.sinh(w * period / 2)
    v = half * w * math.cosh(w * tau) / math.sinh(w * period / 2)
    return x + v / w


def _flow(xi: float, p: float, a: float, w: float, dt: float) -> float:
    """xi after dt under a constant centre of pressure p and push a."""
    rest = p - a / w ** 2
    return (xi - rest) * math.exp(w * dt) + rest


def _capture_force(onset_s, push_s, land_s, land_m, sign, xi0, lim: Limits) -> float:
    """The largest force (>= 0) recovered by landing at (land_s, land_m)."""
    w = lim.omega_rad_s
    p_old = sign * (lim.sole_ahead_m if sign > 0 else lim.sole_behind_m)
    p_new = land_m + p_old
    end = max(land_s, onset_s + push_s)

    def xi_at_end(force_n: float) -> float:
        a = sign * force_n / lim.mass_kg
        xi, t = xi0, onset_s
        for t1, p in ((land_s, p_old), (end, p_new)):      # the stance foot, then the landed one
            pushed_until = min(max(onset_s + push_s, t), t1)
            xi = _flow(xi, p, a, w, pushed_until - t)
            xi = _flow(xi, p, 0.0, w, t1 - pushed_until)
            t = t1
        return xi
    base, unit = xi_at_end(0.0), xi_at_end(1.0) - xi_at_end(0.0)
    if sign * unit <= 0:
        return math.inf
    return max(0.0, sign * (p_new - base) / (sign * unit))


def bound(onset_s: float, lim: Limits, sign: int = 1, push_s: float = 0.2) -> Bound:
    """The stepping bound at one onset, for a push (sign +1) or a pull (-1)."""
    lift = _lift_off(onset_s, lim)
    xi0 = _nominal_xi(onset_s, lift, lim)
    swung = min(max(onset_s - lift, 0.0), lim.ss_s) / lim.ss_s
    start = lim.step_len_m * (2 * swung - 1)           # the swing foot at the onset

    def place(t: float) -> float:
        reach = lim.swing_speed_m_s * (t - onset_s)
        return min(lim.step_max_m, start + reach) if sign > 0 else max(lim.step_min_m, start - reach)
    best = (0.0, onset_s, place(onset_s))
    n = int(round(LAND_SPAN_S / LAND_STEP_S))
    for i in range(n + 1):
        t = onset_s + i * LAND_STEP_S
        f = _capture_force(onset_s, push_s, t, place(t), sign, xi0, lim)
        if f > best[0]:
            best = (f, t, place(t))
    planned = max(onset_s, lift + lim.ss_s - lim.touchdown_lead_s)
    alone = _capture_force(onset_s, push_s, planned, place(planned), sign, xi0, lim)
    return Bound(round(best[0], 1), round(best[1], 3), round(best[2], 4), round(alone, 1))
