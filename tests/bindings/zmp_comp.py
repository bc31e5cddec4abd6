"""ctypes bindings of the ZMP compensator (firmware/core/zmp_comp.h through
zmp_comp_shim.c in build/libfwapp.so) and of the touchdown impedance law
(foot_imp.h, foot_imp_shim.c). q16=True: the same sources built
in Q16.16 (make q16, build/q16/libfwapp.so)."""
import ctypes

import numpy as np

from . import check_abi, floats, ptr, zeros
from . import lib as _any_lib

FORCE, EQ12 = 1, 0
IDLE, ACTIVE, RETURN = 0, 1, 2
SINGULAR, SATURATED, UNLOAD, REACH = 1, 2, 4, 8
INPUTS = ("zmp_valid", "zmp_rel", "base_rel", "base_xdd", "base_z", "swing_rel", "swing_z", "swing_xdd",
          "swing_zdd", "fz_total", "single_support")
DEFAULTS = ("zdd_max", "fz_min", "m_total", "dz_min", "dz_max", "return_s", "band", "dt")
OUT = ("dz", "dzd", "dzdd", "e_acc", "mode", "flags")
FI_INPUTS = ("stiffness", "zeta", "mobility", "damping_cap", "dt", "pressing", "x", "x_ref", "v", "v_ref",
             "a_ref", "f0")
FI_OUT = ("mass", "damping", "acc", "force", "capped")


def lib(q16: bool = False):
    """The float or the Q16.16 build, its compensator's and touchdown law's shims checked."""
    L = check_abi(_any_lib(q16), "zc_shim", {"defaults": len(DEFAULTS), "inputs": len(INPUTS), "out": len(OUT)})
    return check_abi(L, "fi_shim", {"in": len(FI_INPUTS), "out": len(FI_OUT)})


def defaults() -> dict:
    out = zeros(len(DEFAULTS))
    lib().zc_shim_defaults(ptr(out))
    return dict(zip(DEFAULTS, out.astype(float)))


def _inputs(**kw):
    v = {"zmp_valid": 1, "base_z": 0.58, "fz_total": 157.0}
    v.update(kw)
    return floats([float(v.get(k, 0.0)) for k in INPUTS], len(INPUTS))


def e_acc(form=FORCE, boundary=0.035, q16=False, **kw):
    flags = ctypes.c_uint(0)
    x = _inputs(**kw)
    lib(q16).zc_shim_e_acc.restype = ctypes.c_float
    e = lib(q16).zc_shim_e_acc(ctypes.c_int(form), ptr(x), ctypes.c_float(boundary),
                            ctypes.byref(flags))
    return float(e), flags.value


class Compensator:
    def __init__(self, enabled=True, form=FORCE, k_gain=3.0, heel=False, q16=False, planned=False):
        self.enabled = int(enabled) | (2 if heel else 0) | (4 if planned else 0)
        self.form, self.k_gain = form, k_gain
        self.lib = lib(q16)
        self.state = ctypes.create_string_buffer(self.lib.zc_shim_state_size())
        self.lib.zc_shim_reset(self.state)

    def step(self, **kw) -> dict:
        x = _inputs(**kw)
        out = zeros(len(OUT))
        self.lib.zc_shim_step(ctypes.c_int(self.enabled), ctypes.c_int(self.form), ctypes.c_float(self.k_gain),
                           ptr(x), self.state, ptr(out))
        o = out.astype(float)
        return {"dz": o[0], "dzd": o[1], "dzdd": o[2], "e_acc": o[3], "mode": int(o[4]), "flags": int(o[5])}



def foot_axis(q16=False, **kw) -> dict:
    """One axis of the touchdown impedance law (foot_imp.h)."""
    v = floats([float(kw.get(k, 0.0)) for k in FI_INPUTS], len(FI_INPUTS))
    out = zeros(len(FI_OUT))
    lib(q16).fi_shim_axis(ptr(v), ptr(out))
    o = out.astype(float)
    return {"mass": o[0], "damping": o[1], "acc": o[2], "force": o[3], "capped": bool(o[4])}


def is_q16(q16: bool) -> bool:
    return bool(lib(q16).zc_shim_q16())


def may_act(planned_single=True, swing_down=False, stepping=False, balance_dcm=False, dcm_beyond=False,
            q16=False) -> bool:
    """zc_may_act: whether the compensator acts in this cycle (docs/compensator.md)."""
    return bool(lib(q16).zc_shim_may_act(*(ctypes.c_int(int(v)) for v in (planned_single, swing_down, stepping,
                                                                           balance_dcm, dcm_beyond))))


def lift_fits(dz_max: float, zdd_max: float, ss_left_s: float, q16=False) -> bool:
    """zc_lift_fits: whether a lift begun with ss_left_s to go stops before the touchdown."""
    return bool(lib(q16).zc_shim_lift_fits(ctypes.c_float(dz_max), ctypes.c_float(zdd_max),
                                           ctypes.c_float(ss_left_s)))
