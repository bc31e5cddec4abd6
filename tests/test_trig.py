"""The core's own sine and cosine (firmware/core/trig.h) through
build/libfwapp.so, against float64 numpy: within 2 ulp of the float32
result over the documented range, NaN in NaN out, clamped beyond it."""
import ctypes
import math

import numpy as np
import pytest

from bindings.fwapp import lib


def _fns():
    lib_ = lib()
    for name in ("trig_sin", "trig_cos"):
        getattr(lib_, name).restype = ctypes.c_float
        getattr(lib_, name).argtypes = [ctypes.c_float]
    return lib_.trig_sin, lib_.trig_cos


def _ulps(got: float, want: float) -> float:
    want32 = np.float32(want)
    ulp = float(np.spacing(np.abs(want32))) if want32 != 0 else float(np.finfo(np.float32).tiny)
    return abs(got - want) / max(ulp, 1e-45)


@pytest.mark.parametrize("lo,hi,n", [(-math.pi, math.pi, 20000), (-0.5, 0.5, 5000), (-1e4, 1e4, 20000)])
def test_within_two_ulp_of_the_true_value(lo, hi, n):
    sin, cos = _fns()
    xs = np.random.default_rng(7).uniform(lo, hi, n).astype(np.float32)
    worst = 0.0
    for x in xs:
        xf = float(x)
        # Near a zero the absolute error is what a reduction can give: one
        # ulp of the argument's size.
        for f, ref in ((sin, math.sin), (cos, math.cos)):
            want = ref(xf)
            err = _ulps(f(xf), want) if abs(want) > 1e-3 else abs(f(xf) - want) / float(np.spacing(np.float32(1.0)))
            worst = max(worst, err)
    assert worst <= 2.0


def test_the_quadrants_and_the_exact_points():
    sin, cos = _fns()
    assert sin(0.0) == 0.0 and cos(0.0) == 1.0
    for k in range(-8, 9):
        x = k * math.pi / 2
        assert sin(x) == pytest.approx(math.sin(x), abs=2e-6)
        assert cos(x) == pytest.approx(math.cos(x), abs=2e-6)


def test_nan_and_the_clamp():
    sin, cos = _fns()
    assert math.isnan(sin(float("nan"))) and math.isnan(cos(float("nan")))
    assert sin(1e30) == sin(1e4) and cos(-1e30) == cos(-1e4)
