"""Capture-point stepping alone (firmware/core/step_adjust.h, through
tests/bindings/balance.py) on the gait module's default plan, against a float64
reference written here from the header's rules."""
import math

import numpy as np
import pytest

from bindings import balance

pytestmark = pytest.mark.usefixtures("built")

DT = 0.001
SS2 = (1.65, 2.20)          # the default plan's second single support (gait time): the left foot swings


class Reference:
    """The landing offset of one single support, in float64."""

    def __init__(self, p):
        self.p, self.delta, self.rate, self.target, self.land = p, 0.0, 0.0, 0.0, 0.0

    def predicted(self, e, remaining):
        c = self.p["sole_ahead"] if e > 0 else self.p["sole_behind"]
        if abs(e) <= c:
            return e
        grown = c + (abs(e) - c) * math.exp(self.p["omega"] * remaining)
        return math.copysign(grown, e)

    def step(self, nom, st, base_x, base_xd):
        p, w = self.p, self.p["omega"]
        swing = int(nom["swing_leg"])
        sup = 1 - swing
        remaining = nom["phase_duration"] - nom["phase_time"]
        e = (base_x + base_xd / w) - (nom["base_x"] + st["base_off"] + nom["base_xd"] / w)
        a = p["dt"] / (p["filter"] + p["dt"])
        horizon = max(remaining - p["touchdown_lead"], 0.0)
        self.land += a * (self.predicted(e, horizon) - self.land)
        db = p["deadband"]
        target = self.land * min(max((abs(self.land) - db) / db, 0.0), 1.0)
        fh = (nom["foothold_l"], nom["foothold_r"])
        off = (st["off_l"], st["off_r"])
        step_nom = fh[swing] - fh[sup]
        lo, hi = p["step_min"] - step_nom, p["step_max"] - step_nom
        span_nom = fh[swing] - nom["liftoff"] + off[sup] - off[swing]
        span_max = p["swing_speed_max"] * nom["phase_duration"]
        lo, hi = max(lo, -span_max - span_nom), min(hi, span_max - span_nom)
        target = min(max(target, lo), max(hi, lo))
        if remaining > p["freeze"]:
            self.target = target
        wf, dt = p["follow"], p["dt"]
        acc = min(max(wf * wf * (self.target - self.delta) - 2 * wf * self.rate, -p["acc_max"]), p["acc_max"])
        self.rate = min(max(self.rate + acc * dt, -p["rate_max"]), p["rate_max"])
        self.delta += self.rate * dt
        return self.delta




def run(stepper, t0, t1, disturb=None):
    """Cycles from t0 to t1 with the base on its nominal reference plus
    disturb(t) = (dx, dxd), which adds to the estimate the module sees."""
    out = []
    probe = balance.Stepper(**stepper.params)   # the nominal base of each instant, from a disabled twin
    probe._p[0] = 0.0
    for k in range(int(round(t0 / DT)), int(round(t1 / DT))):
        t = k * DT
        nom, _, _ = probe.step(t, 0.0, 0.0)
        dx, dxd = disturb(t) if disturb else (0.0, 0.0)
        out.append((t, *stepper.step(t, nom["base_x"] + dx, nom["base_xd"] + dxd)))
    return out


def test_disabled_the_reference_passes_untouched():
    s = balance.Stepper(enabled=0)
    for t in np.arange(0.0, 9.0, 0.037):
        nom, adj, st = s.step(float(t), 0.5, 3.0)
        assert adj == nom and st["delta"] == 0.0


def test_an_undisturbed_walk_keeps_every_nominal_foothold_exactly():
    s = balance.Stepper(enabled=1)
    for t, nom, adj, st in run(s, 0.0, 9.0):
        assert adj == nom, t


def test_the_landing_offset_follows_the_float64_reference():
    """A 0.3 m/s velocity error from 1.8 s on (a push's aftermath): each
    cycle's offset against the reference's, from the same state. The
    reference is the place's rule: the plan's landing time (timing 0)."""
    s = balance.Stepper(enabled=1, timing=0)
    ref = Reference(s.params)
    worst, moved = 0.0, 0.0
    for t, nom, adj, st in run(s, 0.0, SS2[1] - DT, lambda t: (0.0, 0.3) if t >= 1.8 else (0.0, 0.0)):
        if nom["segment"] != balance.SEG_SS or not SS2[0] <= t:
            continue
        want = ref.step(nom, st, nom["base_x"], nom["base_xd"] + (0.3 if t >= 1.8 else 0.0))
        worst = max(worst, abs(st["delta"] - want))
        moved = max(moved, st["delta"])
    assert moved > 0.05          # the error is far past the deadband: the foothold moved
    assert worst < 2e-5


def test_the_foothold_lands_on_the_predicted_capture_point():
    """A DCM error e held ahead of the sole's reach: the landing moves by
    c + (e - c) exp(w T), T the time to the landing, as long as the legs
    reach."""
    s = balance.Stepper(enabled=1, timing=0)
    e = 0.09          # its capture point well past twice the deadband
    p = s.params
    rows = run(s, 0.0, 1.95, lambda t: (e, 0.0) if t >= 1.85 else (0.0, 0.0))
    t, nom, adj, st = rows[-1]
    # The low pass lags a prediction that falls as the landing nears by
    # its time constant: the prediction of filter_s ago.
    remaining = nom["phase_duration"] - nom["phase_time"] - p["touchdown_lead"] + p["filter"]
    want = p["sole_ahead"] + (e - p["sole_ahead"]) * math.exp(p["omega"] * remaining)
    assert st["target"] == pytest.approx(want, abs=2e-3)
    # The offset follows its target (30 rad/s, critically damped); at the
    # landing it lags a target that fell as the landing neared by under
    # 1 cm. The foothold is the offset.
    t, nom, adj, st = run(balance.Stepper(enabled=1, timing=0), 0.0, SS2[1] - DT,
                          lambda t: (e, 0.0) if t >= 1.85 else (0.0, 0.0))[-1]
    assert st["delta"] == pytest.approx(st["target"], abs=0.01)
    assert adj["foothold_l"] == pytest.approx(nom["foothold_l"] + st["delta"], abs=1e-6)


def test_the_swing_path_runs_from_its_lift_off_to_the_new_foothold():
    s = balance.Stepper(enabled=1, timing=0)
    rows = run(s, 0.0, SS2[1] + 0.05, lambda t: (0.05, 0.2) if t >= 1.7 else (0.0, 0.0))
    ss = [r for r in rows if SS2[0] <= r[0] < SS2[1] - DT / 2 and r[1]["segment"] == balance.SEG_SS]
    first, last = ss[0], ss[-1]
    assert first[2]["foot_l_x"] == pytest.approx(first[1]["liftoff"], abs=1e-6)
    delta = last[3]["delta"]
    assert last[2]["foot_l_x"] == pytest.approx(last[1]["foothold_l"] + delta, abs=2e-4)
    # The reference's velocity is the path's own: d/dt of x where the target held still (the freeze).
    frozen = [r for r in ss if r[1]["segment"] == balance.SEG_SS
              and r[1]["phase_duration"] - r[1]["phase_time"] < 0.09]
    xs = np.array([r[2]["foot_l_x"] for r in frozen])
    vs = np.array([r[2]["foot_l_xd"] for r in frozen])
    assert np.max(np.abs(np.gradient(xs, DT)[1:-1] - vs[1:-1])) < 5e-3
    # After the landing the plan is translated onto the new foothold: the base and the next footholds.
    after = rows[-1]
    assert after[3]["off_l"] == pytest.approx(delta, abs=1e-7)
    assert after[3]["base_off"] == pytest.approx(delta, abs=1e-7)
    assert after[2]["base_x"] == pytest.approx(after[1]["base_x"] + delta, abs=1e-6)
    assert after[2]["foothold_l"] == pytest.approx(after[1]["foothold_l"] + delta, abs=1e-6)
    assert after[2]["foothold_r"] == pytest.approx(after[1]["foothold_r"], abs=1e-7)


def test_the_legs_reach_bounds_the_step_both_ways():
    p = balance.sa_defaults()
    for e, bound in ((1.0, p["step_max"]), (-1.0, p["step_min"])):
        s = balance.Stepper(enabled=1, timing=0)
        rows = run(s, 0.0, 2.05, lambda t: (e, 0.0) if t >= 1.7 else (0.0, 0.0))
        t, nom, adj, st = rows[-1]
        assert st["target"] + nom["foothold_l"] - nom["foothold_r"] == pytest.approx(bound, abs=1e-5)
        assert adj["foothold_l"] - adj["foothold_r"] == pytest.approx(bound, abs=1e-3)
        assert st["limited"] == 1


def test_the_target_is_held_over_the_swings_last_part():
    """Over the last freeze_s the target stands still while the error keeps
    growing; the offset settles on it without a jump in its rate."""
    s = balance.Stepper(enabled=1)
    rows = run(s, 0.0, SS2[1] - DT, lambda t: (0.0, 0.5 * (t - 1.8)) if t >= 1.8 else (0.0, 0.0))
    p = s.params
    late = [r[3] for r in rows if r[1]["segment"] == balance.SEG_SS and SS2[0] <= r[0]
            and r[1]["phase_duration"] - r[1]["phase_time"] <= p["freeze"] - DT]
    targets = [st["target"] for st in late]
    assert len(late) > 0.8 * p["freeze"] / DT and max(targets) == min(targets) and targets[0] > 0.0
    rates = np.array([st["delta_rate"] for st in late])
    assert np.max(np.abs(np.diff(rates))) <= p["acc_max"] * DT * 1.0001
    # ... and the offset closes on it.
    assert abs(late[-1]["delta"] - targets[0]) < abs(late[0]["delta"] - targets[0])


def test_the_swing_shape_is_the_plans_own():
    """gait_swing_shape at the plan's own clock gives the plan's swing path:
    x = a + (b - a) q(c), z = z_f + h beta(c), and their rates."""
    s = balance.Stepper(enabled=0)
    h, T = s.params["swing_height"], SS2[1] - SS2[0]
    worst = 0.0
    for t in np.arange(SS2[0] + 0.01, SS2[1] - 0.01, 0.013):
        nom, _, _ = s.step(float(t), 0.0, 0.0)
        c = 2.0 * nom["phase_time"] / T - 1.0
        g = balance.swing_shape(c)
        a, b = nom["liftoff"], nom["foothold_l"]
        worst = max(worst, abs(a + (b - a) * g["q"] - nom["foot_l_x"]),
                    abs(nom["foothold_z"] + h * g["beta"] - nom["foot_l_z"]),
                    abs((b - a) * g["dq"] * 2.0 / T - nom["foot_l_xd"]) * 0.01,
                    abs(h * g["dbeta"] * 2.0 / T - nom["foot_l_zd"]) * 0.01)
    assert worst < 2e-6


def test_timing_lands_sooner_where_the_capture_point_is_out_of_reach():
    """A DCM error whose capture point at the planned landing lies beyond
    the legs' reach: the swing's clock runs faster (at most time_rate_max,
    slewing), the swing reaches its foothold before the gait's single
    support ends, and waits there at rest; chosen with the place (timing 2,
    the default) no later. Without timing it does not."""
    p = balance.sa_defaults()
    assert p["timing"] == 2.0          # --step-timing adapt by default (off: the plan's)
    for timing in (0, 1, 2):
        s = balance.Stepper(enabled=1, timing=timing)
        rows = run(s, 0.0, SS2[1] - 2 * DT, lambda t: (0.15, 0.0) if t >= 1.85 else (0.0, 0.0))
        st = [r[3] for r in rows if SS2[0] <= r[0]]
        rates = np.array([x["time_rate"] for x in st])
        if not timing:
            assert np.all(rates == 1.0) and st[-1]["warped"] == 0
            continue
        t, nom, adj, last = rows[-1]
        # The rate's bound: time_rate_max, or the swing's average speed over its new span.
        span = adj["foothold_l"] - adj["liftoff"]
        cap = min(p["time_rate_max"], p["swing_speed_max"] * (SS2[1] - SS2[0]) / span)
        assert 1.5 < rates.max() <= cap * 1.01 and st[-1]["warped"] == 1
        assert np.max(np.abs(np.diff(rates))) <= p["time_rate_slew"] * DT * 1.0001
        assert last["phase"] == 1.0
        assert adj["foot_l_z"] == pytest.approx(adj["foothold_z"], abs=1e-7) and adj["foot_l_zd"] == 0.0
        assert adj["foot_l_x"] == pytest.approx(adj["foothold_l"], abs=1e-6) and adj["foot_l_xd"] == 0.0
        # On its own clock the path's velocity is its position's rate.
        warped = [r for r in rows if r[3]["warped"] and r[3]["phase"] < 0.95 and r[1]["segment"] == balance.SEG_SS]
        xs = np.array([r[2]["foot_l_x"] for r in warped])
        vs = np.array([r[2]["foot_l_xd"] for r in warped])
        zs = np.array([r[2]["foot_l_z"] for r in warped])
        zvs = np.array([r[2]["foot_l_zd"] for r in warped])
        assert len(warped) > 20
        assert np.max(np.abs(np.gradient(xs, DT)[1:-1] - vs[1:-1])) < 0.02
        assert np.max(np.abs(np.gradient(zs, DT)[1:-1] - zvs[1:-1])) < 0.02


@pytest.mark.parametrize("e", [0.03, 0.05, 0.08, -0.05, -0.1])
def test_a_landing_one_step_cannot_capture_starts_the_next_step_at_once(e):
    """A DCM error that comes in the swing's last moments (the landing keeps
    its foothold): at the landing the module counts the steps it needs
    (capture.h: the sole's reach, a step's reach beyond the plan's, the next
    step on the plan's time); with n_step 2, more than one skips the double
    support (the gait's clock, as the node runs it, jumps to the next single
    support), with n_step 1 only a long step does."""
    p = balance.sa_defaults()
    ds = 0.1
    side = "ahead" if e > 0 else "behind"
    reach = p["step_max"] - 0.12 if e > 0 else 0.12 - p["step_min"]
    d = balance.cap_regions(omega=p["omega"], sole=p[f"sole_{side}"], step=reach,
                            step_time=ds + (SS2[1] - SS2[0]) - p["touchdown_lead"])
    needed = next((n for n, dn in enumerate(d) if abs(e) <= dn), balance.CAP_STEPS_MAX + 1)
    for n_step, skips in ((1, False), (2, needed > 1)):
        s = balance.Stepper(enabled=1, n_step=n_step)
        probe = balance.Stepper(enabled=0)
        skip, first_ds = 0.0, None
        for k in range(int(round((SS2[1] + 0.02) / DT))):
            t = k * DT + skip          # the node's gait time: its clock plus what the stepping skipped
            nom, _, _ = probe.step(t, 0.0, 0.0)
            dx = e if k * DT >= SS2[1] - 0.03 else 0.0
            nom, adj, st = s.step(t, nom["base_x"] + dx, nom["base_xd"])
            skip = st["time_skip"]
            if first_ds is None and nom["segment"] != balance.SEG_SS and k * DT > SS2[1] - 0.01:
                first_ds = st
        assert first_ds["off_l"] == 0.0 and first_ds["steps_needed"] == needed      # landed where planned
        assert skip == (pytest.approx(ds, abs=2e-3) if skips else 0.0)            # all of it, at its start
