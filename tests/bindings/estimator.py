"""ctypes bindings of the firmware's sensed ZMP (firmware/core/zmp.h) and base
state estimator (firmware/core/estimator.h), through estimator_shim.c
in build/libfwapp.so, in numpy float64 arrays. The firmware computes in
float32: the arguments are narrowed on the way in. Whole sessions go through
in one call (zmp_sense over n samples, Estimator.run over n cycles)."""
import ctypes

import numpy as np

from . import check_abi, floats, ints, ptr, zeros
from . import lib as _any_lib

LEFT, RIGHT = 0, 1
SUPPORT_NONE, SUPPORT_LEFT, SUPPORT_RIGHT, SUPPORT_BOTH = 0, 1, 2, 3
BAD = {"q": 1, "qd": 2, "pitch": 4, "pitch_rate": 8, "accel": 16, "force": 32, "support": 64}

ZMP_PARAM_FIELDS = ("foot_min_n", "total_min_n", "sole_heel_m", "sole_toe_m", "cop_margin_m", "force_max_n",
                    "moment_max_nm", "pos_max_m")
EST_PARAM_FIELDS = ("dt_s", "sole_rest_z_m", "pad_compliance_m_per_n", "pivot_on_sole", "blend_min_n", "vel_blend",
                    "pos_max_m", "vel_max_m_s", "acc_max_m_s2")
# Per cycle, in this order (estimator_shim.c).
EST_INPUTS = ("q_hip_l", "q_knee_l", "q_ankle_l", "q_hip_r", "q_knee_r", "q_ankle_r",
              "qd_hip_l", "qd_knee_l", "qd_ankle_l", "qd_hip_r", "qd_knee_r", "qd_ankle_r",
              "pitch", "pitch_rate", "imu_ax", "imu_az", "fz_l", "fz_r")
EST_OUTPUTS = ("base_x", "base_z", "pitch", "vx", "vz", "wy", "ax", "az", "ankle_x_l", "ankle_z_l", "ankle_x_r",
               "ankle_z_r")

_F = ctypes.POINTER(ctypes.c_float)
_I = ctypes.POINTER(ctypes.c_int)


ZMP_OUT, ZMP_FLAGS, EST_FLAGS = ("x", "fz_total", "cop_l", "cop_r"), 4, 2


def _lib():
    L = check_abi(_any_lib(), "est_shim", {"zmp_params": len(ZMP_PARAM_FIELDS), "zmp_feet": 10,
                                            "zmp_out": len(ZMP_OUT), "zmp_flags": ZMP_FLAGS,
                                            "est_params": len(EST_PARAM_FIELDS), "est_in": len(EST_INPUTS),
                                            "est_out": len(EST_OUTPUTS), "est_flags": EST_FLAGS})
    L.est_shim_size.restype = ctypes.c_size_t
    L.zmp_shim_relative.argtypes = [ctypes.c_float, ctypes.c_int, ctypes.c_float]
    L.zmp_shim_relative.restype = ctypes.c_float
    L.est_shim_init.argtypes = [ctypes.c_void_p, _F, _F, ctypes.c_float]
    L.est_shim_contact.argtypes = [ctypes.c_int, ctypes.c_uint, _F, ctypes.c_float, ctypes.c_float, _I]
    return L


def _params(fields, defaults, overrides):
    unknown = set(overrides) - set(fields)
    if unknown:
        raise KeyError(f"unknown parameters {sorted(unknown)}")
    p = dict(defaults)
    p.update(overrides)
    return floats([p[f] for f in fields])


# ---------------------------------------------------------------- ZMP

def zmp_defaults() -> dict:
    out = zeros(len(ZMP_PARAM_FIELDS))
    _lib().zmp_shim_params_default(ptr(out))
    return dict(zip(ZMP_PARAM_FIELDS, out.astype(float)))


def zmp_sense(feet, **params):
    """feet: (n, 2, 5) or (2, 5): per foot (fx, fz, my, ankle_x, ankle_z),
    left then right. Returns a dict of arrays: x, fz_total, cop_l, cop_r,
    valid, feet (bits), saturated, bad_input."""
    a = np.asarray(feet, dtype=float)
    single = a.ndim == 2
    a = floats(a.reshape(-1, 10))
    n = a.size // 10
    out = zeros(len(ZMP_OUT) * n)
    flags = zeros(ZMP_FLAGS * n, np.int32)
    p = _params(ZMP_PARAM_FIELDS, zmp_defaults(), params) if params else None
    _lib().zmp_shim_sense(ctypes.c_int(n), None if p is None else ptr(p), ptr(a), ptr(out), ptr(flags))
    out = out.astype(float).reshape(n, len(ZMP_OUT))
    flags = flags.reshape(n, ZMP_FLAGS)
    r = {"x": out[:, 0], "fz_total": out[:, 1], "cop_l": out[:, 2], "cop_r": out[:, 3],
         "valid": flags[:, 0].astype(bool), "feet": flags[:, 1], "saturated": flags[:, 2].astype(bool),
         "bad_input": flags[:, 3].astype(bool)}
    return {k: v[0] for k, v in r.items()} if single else r


def zmp_relative(x, valid, ankle_x) -> float:
    """zmp_relative: x minus the ankle, clamped to +-1 m; 0 for an invalid ZMP."""
    return _lib().zmp_shim_relative(float(x), int(bool(valid)), float(ankle_x))


# ---------------------------------------------------------------- estimator

def est_defaults() -> dict:
    out = zeros(len(EST_PARAM_FIELDS))
    _lib().est_shim_params_default(ptr(out))
    return dict(zip(EST_PARAM_FIELDS, out.astype(float)))


class Estimator:
    """One est_t (with its parameters) in a ctypes buffer."""

    def __init__(self, q0, pitch0=0.0, **params):
        self.buf = ctypes.create_string_buffer(_lib().est_shim_size())
        p = _params(EST_PARAM_FIELDS, est_defaults(), params)
        _lib().est_shim_init(self.buf, ptr(p), ptr(floats(q0, 6)), ctypes.c_float(pitch0))

    def output(self) -> dict:
        out = zeros(len(EST_OUTPUTS))
        flags = zeros(EST_FLAGS, np.int32)
        _lib().est_shim_output(self.buf, ptr(out), ptr(flags))
        r = dict(zip(EST_OUTPUTS, out.astype(float)))
        r["support"], r["bad_inputs"] = int(flags[0]), int(flags[1])
        return r

    def run(self, inputs, support):
        """inputs: (n, 18) in EST_INPUTS order; support: an int or (n,) ints.
        Returns a dict of (n,) arrays, EST_OUTPUTS plus support and bad_inputs."""
        a = np.asarray(inputs, dtype=float)
        if a.ndim == 1:
            a = a[None, :]
        n = a.shape[0]
        a = floats(a, n * len(EST_INPUTS))
        s = ints(np.broadcast_to(np.asarray(support), (n,)))
        out = zeros(n * len(EST_OUTPUTS))
        flags = zeros(EST_FLAGS * n, np.int32)
        _lib().est_shim_run(self.buf, ctypes.c_int(n), ptr(a), ptr(s), ptr(out), ptr(flags))
        out = out.astype(float).reshape(n, len(EST_OUTPUTS))
        r = {k: out[:, i] for i, k in enumerate(EST_OUTPUTS)}
        r["support"] = flags[0::2].copy()
        r["bad_inputs"] = flags[1::2].copy()
        return r


def contact_from_forces(fz, on_n, off_n, prev=SUPPORT_BOTH):
    """fz: (n, 2) loads; the support guess of each cycle from the one before."""
    a = floats(fz)
    n = a.size // 2
    out = zeros(n, np.int32)
    _lib().est_shim_contact(ctypes.c_int(n), ctypes.c_uint(prev), ptr(a), ctypes.c_float(on_n),
                            ctypes.c_float(off_n), ptr(out))
    return out
