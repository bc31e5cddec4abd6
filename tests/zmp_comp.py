"""ctypes bindings of the ZMP compensator (firmware/core/zmp_comp.h through
tools/zmp_comp_shim.c in build/libfwapp.so)."""
import ctypes

import numpy as np

from fwapp import lib

FORCE, EQ12 = 1, 0
IDLE, ACTIVE, RETURN = 0, 1, 2
SINGULAR, SATURATED, UNLOAD, REACH = 1, 2, 4, 8
_F = ctypes.POINTER(ctypes.c_float)
INPUTS = ("zmp_valid", "zmp_rel", "base_rel", "base_xdd", "base_z", "swing_rel", "swing_z", "swing_xdd",
          "swing_zdd", "fz_total", "single_support")


def defaults() -> dict:
    out = np.zeros(8, dtype=np.float32)
    lib().zc_shim_defaults(out.ctypes.data_as(_F))
    return dict(zip(("zdd_max", "fz_min", "m_total", "dz_min", "dz_max", "return_s", "band", "dt"),
                    out.astype(float)))


def _inputs(**kw):
    v = {"zmp_valid": 1, "base_z": 0.58, "fz_total": 157.0}
    v.update(kw)
    return np.array([float(v.get(k, 0.0)) for k in INPUTS], dtype=np.float32)


def e_acc(form=FORCE, boundary=0.035, **kw):
    flags = ctypes.c_uint(0)
    x = _inputs(**kw)
    lib().zc_shim_e_acc.restype = ctypes.c_float
    e = lib().zc_shim_e_acc(ctypes.c_int(form), x.ctypes.data_as(_F), ctypes.c_float(boundary),
                            ctypes.byref(flags))
    return float(e), flags.value


class Compensator:
    def __init__(self, enabled=True, form=FORCE, k_gain=3.0, heel=False):
        self.enabled, self.form, self.k_gain = int(enabled) | (2 if heel else 0), form, k_gain
        self.state = ctypes.create_string_buffer(lib().zc_shim_state_size())
        lib().zc_shim_reset(self.state)

    def step(self, **kw) -> dict:
        x = _inputs(**kw)
        out = np.zeros(6, dtype=np.float32)
        lib().zc_shim_step(ctypes.c_int(self.enabled), ctypes.c_int(self.form), ctypes.c_float(self.k_gain),
                           x.ctypes.data_as(_F), self.state, out.ctypes.data_as(_F))
        o = out.astype(float)
        return {"dz": o[0], "dzd": o[1], "dzdd": o[2], "e_acc": o[3], "mode": int(o[4]), "flags": int(o[5])}
