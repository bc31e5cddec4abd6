"""The controller options' number parser (firmware/app/fw_options.c,
fw_options_number): the ports' one parser, without the C library's
strtod (double arithmetic in software on the Cortex-M4F). Every accepted
text gives the float nearest its decimal value for the options' kind of
numbers, and everything else is refused."""
import ctypes

import numpy as np
import pytest

from bindings import fwapp


def _number(text, lo=-1e30, hi=1e30):
    f = fwapp.lib().fw_options_number
    f.restype = ctypes.c_int
    f.argtypes = [ctypes.c_char_p, ctypes.c_float, ctypes.c_float, ctypes.POINTER(ctypes.c_float)]
    out = ctypes.c_float(0.0)
    ok = f(text.encode(), lo, hi, ctypes.byref(out))
    return ok, out.value


@pytest.mark.parametrize("text", ["0", "12", "-3", "+4.5", "0.12", "0.002", "0.975", "1e-3", "2.5E+2", ".5",
                                  "7.", "0.0012", "1000", "100000", "16000000", "-0.25", "123456789",
                                  "0.000001", "3.14159"])
def test_a_decimal_parses_to_its_nearest_float(built, text):
    ok, v = _number(text)
    assert ok == 1
    assert v == float(np.float32(float(text))), text


@pytest.mark.parametrize("text", ["", "-", "+", ".", "e5", "1e", "1e+", "1.2.3", "12abc", "0x10", "inf", "nan",
                                  " 1", "1 ", "--1", "1e99"])
def test_anything_else_is_refused(built, text):
    assert _number(text)[0] == 0, text


def test_the_range_is_inclusive(built):
    assert _number("0.3", 0.0, np.float32(0.3))[0] == 1
    assert _number("0.31", 0.0, np.float32(0.3))[0] == 0
    assert _number("-0.01", 0.0, 1.0)[0] == 0
