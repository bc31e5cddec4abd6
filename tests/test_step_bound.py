"""The stepping bound (studies/step_bound.py) against an independent
integration of the same pendulum: at the force the closed form gives, a
fine Euler integration of x'' = omega^2 (x - p) + F/M lands the DCM on the
new foot's edge. And the bound behaves as a bound: the free landing time
never does worse than the plan's, more swing speed or reach never less."""
import dataclasses
import math

import pytest

from biped_hil.studies import step_bound, sweep

pytestmark = pytest.mark.usefixtures("built")


@pytest.fixture(scope="module")
def lim():
    return step_bound.Limits.of_node(sweep.FIRST_SS_S)


def _dcm_past_the_edge(lim, onset_s, force_n, land_s, land_m, sign, push_s=0.2, dt=1e-5):
    """By Euler from the nominal state: the DCM's offset from the new foot's
    edge once the push is over and the foot has landed."""
    w, period, half = lim.omega_rad_s, lim.ss_s + lim.ds_s, lim.step_len_m / 2
    lift = step_bound._lift_off(onset_s, lim)
    tau = onset_s - (lift - lim.ds_s / 2) - period / 2
    x = half * math.sinh(w * tau) / math.sinh(w * period / 2)
    v = half * w * math.cosh(w * tau) / math.sinh(w * period / 2)
    edge = lim.sole_ahead_m if sign > 0 else -lim.sole_behind_m
    t = onset_s
    while t < max(land_s, onset_s + push_s) - 1e-12:
        p = edge if t < land_s else land_m + edge
        a = sign * force_n / lim.mass_kg if t < onset_s + push_s else 0.0
        x, v, t = x + v * dt, v + (w * w * (x - p) + a) * dt, t + dt
    return x + v / w - (land_m + edge)


@pytest.mark.parametrize("onset_s", [1.8, 1.962, 2.125, 2.287])
@pytest.mark.parametrize("sign", [1, -1])
def test_at_the_bound_the_dcm_lands_on_the_new_foots_edge(lim, onset_s, sign):
    b = step_bound.bound(onset_s, lim, sign)
    assert b.force_n > 0
    assert _dcm_past_the_edge(lim, onset_s, b.force_n, b.land_s, b.land_m, sign) == pytest.approx(0, abs=2e-3)
    # 5 % more force is not recovered by that landing.
    past = _dcm_past_the_edge(lim, onset_s, 1.05 * b.force_n, b.land_s, b.land_m, sign)
    assert sign * past > 0


@pytest.mark.parametrize("onset_s", sweep.onsets(8))
def test_the_bound_is_a_bound(lim, onset_s):
    for sign in (1, -1):
        b = step_bound.bound(onset_s, lim, sign)
        assert b.force_n >= b.placement_n
        faster = step_bound.bound(onset_s, dataclasses.replace(lim, swing_speed_m_s=3.0), sign)
        longer = step_bound.bound(onset_s, dataclasses.replace(lim, step_max_m=0.4, step_min_m=-0.4), sign)
        assert faster.force_n >= b.force_n and longer.force_n >= b.force_n
        assert sign * b.land_m <= (lim.step_max_m if sign > 0 else -lim.step_min_m) + 1e-9
