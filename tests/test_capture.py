"""N-step capturability alone (firmware/core/capture.h, through
tests/bindings/balance.py): the regions against the header's recursion in
float64, and against the pendulum itself, integrated here step by step."""
import math

import pytest

from bindings import balance

pytestmark = pytest.mark.usefixtures("built")

LIP = dict(omega=4.11, sole=0.045, step=0.2, step_time=0.6)


def regions64(omega, sole, step, step_time, n=balance.CAP_STEPS_MAX):
    d = [sole]
    for _ in range(n):
        d.append(sole + (d[-1] + step - sole) * math.exp(-omega * step_time))
    return d


@pytest.mark.parametrize("lip", [LIP, dict(LIP, step=0.42, step_time=0.3), dict(LIP, sole=0.0, step_time=1.5),
                                 dict(LIP, step=0.0)])
def test_the_regions_are_the_recursions_and_grow_to_its_limit(lip):
    got = balance.cap_regions(**lip)
    assert got == pytest.approx(regions64(**lip), rel=1e-5, abs=1e-7)
    assert all(b >= a for a, b in zip(got, got[1:]))
    limit = lip["sole"] + lip["step"] / (math.exp(lip["omega"] * lip["step_time"]) - 1)
    assert got[-1] <= limit + 1e-6


def test_the_steps_needed_are_the_least_region_that_holds_the_offset():
    d = regions64(**LIP)
    for k in range(-300, 301):
        r = k * 1e-3
        want = next((n for n, dn in enumerate(d) if abs(r) <= dn - 1e-6), None)
        if want is None or any(abs(abs(r) - dn) < 1e-6 for dn in d):
            continue                       # on a boundary: float32 may fall either side
        assert balance.cap_steps_needed(r, **LIP) == want, r
    assert balance.cap_steps_needed(1.0, **LIP) == balance.CAP_STEPS_MAX + 1


def pendulum_steps(r0, omega, sole, step, step_time, n_max=6, dt=1e-4):
    """The steps a pendulum with DCM offset r0 takes to come to rest, by
    Euler: the CoP at the sole's edge, every step_time a step of at most
    `step` towards the DCM; None if it does not within n_max."""
    xi, foot, sign = r0, 0.0, 1.0 if r0 >= 0 else -1.0
    for n in range(n_max + 1):
        if abs(xi - foot) <= sole + 1e-9:
            return n
        for _ in range(int(round(step_time / dt))):
            cop = foot + sign * sole
            xi += omega * (xi - cop) * dt
        foot += sign * min(step, abs(xi - foot))
    return None


@pytest.mark.parametrize("n", [1, 2, 3])
def test_an_offset_inside_d_n_is_captured_in_n_steps_and_one_outside_is_not(n):
    d = regions64(**LIP)
    assert pendulum_steps(d[n] * 0.98, **LIP) <= n
    assert pendulum_steps(d[n] * 1.02 + 1e-3, **LIP) in (None, *range(n + 1, 7))
    assert balance.cap_steps_needed(d[n] * 0.98, **LIP) <= n < balance.cap_steps_needed(d[n] * 1.02 + 1e-3, **LIP)


def test_bad_input_gives_regions_that_still_grow():
    nan = float("nan")
    for key in LIP:
        got = balance.cap_regions(**{**LIP, key: nan})
        assert all(math.isfinite(v) for v in got) and all(b >= a for a, b in zip(got, got[1:])), key
    assert balance.cap_steps_needed(nan, **LIP) == 0
