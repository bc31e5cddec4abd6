"""The DCM (capture point) balance law alone (firmware/core/dcm.h, through
tests/bindings/balance.py), against a float64 reference written here from the
pendulum's equations, and closed around a linear inverted pendulum."""
import math

import numpy as np
import pytest

from bindings import balance

pytestmark = pytest.mark.usefixtures("built")


def reference(omega, gain, x, xd, x_ref, xd_ref, xdd_ref, u, cop_lo, cop_hi):
    """p = p_r + k (xi - xi_r) within [lo, hi]; x'' = w^2 (x - p) + u."""
    xi, xi_ref = x + xd / omega, x_ref + xd_ref / omega
    cop_ref = x_ref - (xdd_ref - u) / omega ** 2
    cop = min(max(cop_ref + gain * (xi - xi_ref), cop_lo), cop_hi)
    return {"xi": xi, "xi_ref": xi_ref, "cop_ref": cop_ref, "cop_cmd": cop, "xdd_cmd": omega ** 2 * (x - cop) + u}


def test_the_law_matches_the_float64_reference_over_random_states():
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(2000):
        omega, gain = rng.uniform(3.0, 6.0), rng.uniform(1.0, 4.0)
        ankle = rng.uniform(-2.0, 2.0)
        kw = {"x": ankle + rng.uniform(-0.2, 0.2), "xd": rng.uniform(-1.0, 1.0),
              "x_ref": ankle + rng.uniform(-0.1, 0.1),
              "xd_ref": rng.uniform(-0.5, 0.5), "xdd_ref": rng.uniform(-3.0, 3.0), "u": rng.uniform(-0.5, 0.5),
              "cop_lo": ankle - 0.04, "cop_hi": ankle + 0.04}
        got = balance.dcm_step(omega, gain, **kw)
        want = reference(omega, gain, **kw)
        for k in want:
            # float32 of positions near 2 m: a few 1e-7 m; the acceleration carries w^2 of it.
            scale = omega ** 2 if k == "xdd_cmd" else 1.0
            worst = max(worst, abs(got[k] - want[k]) / scale)
        xi_err = (kw["x"] + kw["xd"] / omega) - (kw["x_ref"] + kw["xd_ref"] / omega)
        wanted = want["cop_ref"] + gain * xi_err
        if abs(wanted - kw["cop_lo"]) > 1e-5 and abs(wanted - kw["cop_hi"]) > 1e-5:
            assert got["saturated"] == (not kw["cop_lo"] < wanted < kw["cop_hi"])
    assert worst < 2e-6


def test_on_its_reference_the_law_commands_the_reference():
    got = balance.dcm_step(4.11, 1.5, x=0.31, xd=0.2, x_ref=0.31, xd_ref=0.2, xdd_ref=-0.7, u=0.1,
                           cop_lo=0.0, cop_hi=0.5)
    assert got["xdd_cmd"] == pytest.approx(-0.7, abs=1e-5)
    assert got["cop_cmd"] == pytest.approx(got["cop_ref"], abs=1e-7) and not got["saturated"]


def test_the_cop_stays_within_the_feet_and_says_so():
    # A DCM error of 10 cm asks 15 cm of CoP: the feet give 4 cm.
    got = balance.dcm_step(4.11, 1.5, x=0.1, xd=0.0, x_ref=0.0, cop_lo=-0.04, cop_hi=0.04)
    assert got["cop_cmd"] == pytest.approx(0.04) and got["saturated"] == 1
    # The base then accelerates as the pendulum on the sole's edge: w^2 (x - p).
    assert got["xdd_cmd"] == pytest.approx(4.11 ** 2 * (0.1 - 0.04), rel=1e-5)
    back = balance.dcm_step(4.11, 1.5, x=-0.1, xd=0.0, x_ref=0.0, cop_lo=-0.04, cop_hi=0.04)
    assert back["cop_cmd"] == pytest.approx(-0.04) and back["saturated"] == 1


def test_bad_inputs_give_a_finite_bounded_command():
    nan = float("nan")
    got = balance.dcm_step(nan, nan, x=nan, xd=float("inf") * 0, x_ref=0.0, cop_lo=-0.04, cop_hi=0.04)
    assert all(math.isfinite(v) for v in got.values())
    assert -0.04 <= got["cop_cmd"] <= 0.04
    # Limits the wrong way round: the CoP goes to the lower one, never outside both.
    swapped = balance.dcm_step(4.11, 1.5, x=0.05, cop_lo=0.02, cop_hi=-0.02)
    assert swapped["cop_cmd"] == pytest.approx(0.02)


def test_closed_around_a_pendulum_the_dcm_error_decays_at_k_minus_1_times_omega():
    """The LIPM x'' = w^2 (x - p) under the law: e_xi(t) = e_xi(0) exp(-(k - 1) w t)."""
    omega, gain, dt = 4.11, 1.5, 1e-4
    x, xd = 0.02, 0.05           # the reference stands at 0: a 3.2 cm DCM error
    xi0 = x + xd / omega
    for _ in range(int(0.5 / dt)):
        a = balance.dcm_step(omega, gain, x=x, xd=xd, cop_lo=-1.0, cop_hi=1.0)["xdd_cmd"]
        xd += a * dt
        x += xd * dt
    want = xi0 * math.exp(-(gain - 1.0) * omega * 0.5)
    assert x + xd / omega == pytest.approx(want, rel=2e-3)


def test_the_default_gain_is_the_documented_one():
    d = balance.dcm_defaults()
    assert d["gain"] == pytest.approx(5.0) and d["omega"] == pytest.approx(math.sqrt(9.81 / 0.58), abs=0.01)


def test_the_commanded_cop_moves_at_most_its_rate():
    """A foot landing 30 cm ahead widens the range at once; the CoP follows
    at cop_rate per second (5 mm per 1 ms cycle by default), never outside
    the range, and the flag says the law was held."""
    st = balance.DcmState()
    rate = balance.dcm_defaults()["cop_rate"]
    first = balance.dcm_step(4.11, 1.5, st, rate, x=0.0, cop_lo=-0.04, cop_hi=0.04)
    assert first["cop_cmd"] == pytest.approx(0.0, abs=1e-7)
    outs = [balance.dcm_step(4.11, 1.5, st, rate, x=0.2, cop_lo=-0.04, cop_hi=0.34) for _ in range(200)]
    cops = [o["cop_cmd"] for o in outs]
    assert outs[0]["saturated"] == 1 and outs[-1]["saturated"] == 0
    steps = np.diff([0.0] + cops)
    assert np.max(steps) == pytest.approx(rate * 0.001, rel=1e-4)
    assert cops[-1] == pytest.approx(0.3, abs=1e-5)          # k xi = 1.5 x 0.2 inside the new range
    # Range shrinking under the held CoP: the range wins.
    assert balance.dcm_step(4.11, 1.5, st, rate, x=0.2, cop_lo=-0.04, cop_hi=0.04)["cop_cmd"] == pytest.approx(0.04)
