"""Step timing adaptation alone (firmware/core/step_timing.h, through
tests/bindings/balance.py), against a float64 reference written here from
the header's rule: Khadiv's cost over an even grid of landing times."""
import itertools
import math

import pytest

from bindings import balance

pytestmark = pytest.mark.usefixtures("built")

W = 4.11
BASE = dict(err=0.0, sole=0.045, omega=W, gain=1.0, deadband=0.02, planned=0.24, soonest=0.096, latest=0.48,
            foot=-0.15, move=3.0, offset_lo=-0.42, offset_hi=0.2)


def reference(p: dict, i: dict) -> list[tuple[float, float, float, float]]:
    """Every candidate's (cost, T, offset, uncaptured), in float64: the
    plan's own landing first, then the grid."""
    n = int(p["candidates"])
    out = []
    for t in [i["planned"], *(i["soonest"] + (i["latest"] - i["soonest"]) * k / (n - 1) for k in range(n))]:
        mag = abs(i["err"])
        e = i["err"] if mag <= i["sole"] else math.copysign(i["sole"] + (mag - i["sole"]) * math.exp(W * t), i["err"])
        db = i["deadband"]
        want = e * min(max((abs(e) - db) / db, 0.0), 1.0) * i["gain"]
        lo = min(max(i["foot"] - i["move"] * t, i["offset_lo"]), i["offset_hi"])
        hi = min(max(i["foot"] + i["move"] * t, i["offset_lo"]), i["offset_hi"])
        d = min(max(p["w_offset"] * want / (p["w_offset"] + p["w_step"]), lo), hi)
        r = want - d
        out.append((p["w_offset"] * r * r + p["w_step"] * d * d + p["w_time"] * (t - i["planned"]) ** 2, t, d, r))
    return out


CASES = [dict(BASE, err=e, foot=f, planned=pl, soonest=pl / 2.5, latest=pl / 0.5)
         for e, f, pl in itertools.product((-0.2, -0.08, 0.0, 0.03, 0.06, 0.1, 0.15, 0.3), (-0.3, -0.15, 0.0, 0.1),
                                           (0.06, 0.24, 0.4))]


@pytest.mark.parametrize("inputs", CASES)
def test_the_plan_is_the_float64_grids_best(inputs):
    p = balance.st_defaults()
    got = balance.st_plan(**inputs)
    cands = reference(p, inputs)
    best = min(c[0] for c in cands)
    # The landing is a grid point whose float64 cost is the least, to float's resolution.
    chosen = min(cands, key=lambda c: abs(c[1] - got["land"]))
    assert abs(chosen[1] - got["land"]) < 1e-5
    assert chosen[0] <= best + 1e-5 * max(1.0, best)
    assert got["offset"] == pytest.approx(chosen[2], abs=1e-5)
    assert got["uncaptured"] == pytest.approx(chosen[3], abs=1e-5)
    assert got["cost"] == pytest.approx(chosen[0], rel=1e-4, abs=1e-7)


def test_an_error_inside_the_deadband_keeps_the_plans_time_and_foothold():
    got = balance.st_plan(**dict(BASE, err=0.015))
    assert got["land"] == pytest.approx(BASE["planned"], abs=1e-7)
    assert got["offset"] == 0.0 and got["uncaptured"] == 0.0 and got["cost"] == 0.0


def test_a_growing_error_beyond_the_reach_lands_sooner():
    # The foot can reach the farthest offset soon: the sooner it lands, the less the error has grown.
    got = balance.st_plan(**dict(BASE, err=0.15, foot=0.1))
    assert got["land"] < BASE["planned"] and got["offset"] == pytest.approx(BASE["offset_hi"], abs=1e-6)


def test_a_foot_far_behind_lands_when_it_can_reach():
    # The same error, the foot far from the farthest offset: landing later buys reach.
    near = balance.st_plan(**dict(BASE, err=0.15, foot=0.1, move=1.5))
    far = balance.st_plan(**dict(BASE, err=0.15, foot=-0.3, move=1.5))
    assert far["land"] > near["land"]
    assert far["uncaptured"] > near["uncaptured"] > 0


def test_the_predicted_error_is_the_headers():
    for e, t in ((0.1, 0.2), (-0.2, 0.1), (0.03, 0.5)):
        want = e if abs(e) <= 0.045 else math.copysign(0.045 + (abs(e) - 0.045) * math.exp(W * t), e)
        assert balance.st_predicted_error(e, 0.045, W, t) == pytest.approx(want, rel=1e-5)


def test_bad_input_gives_a_finite_plan_within_the_reach():
    nan = float("nan")
    for key in BASE:
        got = balance.st_plan(**{**BASE, "err": 0.2, key: nan})
        assert all(math.isfinite(v) for v in got.values()), key
        assert BASE["offset_lo"] - 1e-6 <= got["offset"] <= BASE["offset_hi"] + 1e-6 or key.startswith("offset")
    got = balance.st_plan(**dict(BASE, soonest=0.3, latest=0.1))       # the latest before the soonest
    assert got["land"] == pytest.approx(BASE["planned"], abs=1e-6) and got["cost"] == 0.0
