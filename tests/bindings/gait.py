"""ctypes bindings of the firmware's gait planner (firmware/core/gait.h through
gait_shim.c in build/libfwapp.so), in numpy float64 arrays. The planner
computes in float32: the arguments are narrowed on the way in. A whole time
series goes through in one call (Plan.eval)."""
import ctypes

import numpy as np

from . import check_abi, floats, ptr, zeros
from . import lib as _any_lib

LEFT, RIGHT = 0, 1
PHASE_DS, PHASE_SS = 0, 1
SEG_INIT, SEG_SS, SEG_DS, SEG_FINAL, SEG_DONE = range(5)
SUPPORT_LEFT, SUPPORT_RIGHT, SUPPORT_BOTH = 1, 2, 3
PLAN_CLAMPED, PLAN_SINGULAR = 1, 2
CONTACT_LIFTOFF, CONTACT_NONE, CONTACT_TOUCHDOWN = -1, 0, 1

# The orders of gait_shim.c.
PARAM_FIELDS = ("t_init_s", "t_ss_s", "t_ds_s", "t_final_s", "step_len_m", "base_z_m", "base_z_start_m",
                "base_x_start_m", "foot_x_start_m", "clearance_m", "touchdown_depth_m", "pad_thickness_m",
                "ankle_height_m", "base_mass_kg", "swing_mass_kg", "swing_com_ratio", "swing_com_dx_m", "swing_com_dz_m",
                "gravity_m_s2", "n_steps")
_STATE = ("x", "z", "pitch", "xd", "zd", "pitchd", "xdd", "zdd", "pitchdd")
EVAL_FIELDS = (("phase", "segment", "support", "swing_leg", "step", "steps_done", "done", "phase_time",
                "phase_duration")
               + tuple(f"base_{s}" for s in _STATE)
               + tuple(f"foot_l_{s}" for s in _STATE)
               + tuple(f"foot_r_{s}" for s in _STATE)
               + ("foothold_l", "foothold_r", "liftoff_x", "foothold_z", "support_x",
                  "scom_x", "scom_z", "scom_xd", "scom_zd", "scom_xdd", "scom_zdd", "u"))
INFO_FIELDS = ("omega", "k_u", "foothold_z", "swing_height", "period", "t_final_start", "t_end", "x_rest",
               "ncoef", "max_steps")
SS_KINDS = ("first", "middle", "last")
INT_FIELDS = {"phase", "segment", "support", "swing_leg", "step", "steps_done", "done"}

CONTACT_FIELDS = ("on_n", "off_n", "on_cycles", "off_cycles")
_F = ctypes.POINTER(ctypes.c_float)
_I = ctypes.POINTER(ctypes.c_int)


def _lib():
    L = check_abi(_any_lib(), "gait_shim", {"params": len(PARAM_FIELDS), "eval": len(EVAL_FIELDS),
                                             "info": len(INFO_FIELDS) + 18, "contact_params": len(CONTACT_FIELDS)})
    L.gait_shim_plan_size.restype = ctypes.c_size_t
    L.gait_shim_plan.restype = ctypes.c_uint
    L.gait_shim_plan.argtypes = [ctypes.c_void_p, _F, _F, ctypes.c_int]
    L.gait_shim_eval.argtypes = [ctypes.c_void_p, _F, ctypes.c_int, _F]
    L.gait_shim_info.argtypes = [ctypes.c_void_p, _F]
    L.gait_shim_ss_start.restype = ctypes.c_float
    L.gait_shim_ss_start.argtypes = [ctypes.c_void_p, ctypes.c_int]
    L.gait_shim_foothold.restype = ctypes.c_float
    L.gait_shim_foothold.argtypes = [ctypes.c_void_p, ctypes.c_int]
    L.gait_shim_contact_run.argtypes = [_F, ctypes.c_int, _F, ctypes.c_int, _I, _I]
    L.gait_shim_contact_defaults.argtypes = [_F]
    return L


def defaults() -> dict:
    out = zeros(len(PARAM_FIELDS))
    _lib().gait_shim_defaults(ptr(out))
    d = dict(zip(PARAM_FIELDS, out.astype(float)))
    d["n_steps"] = int(d["n_steps"])
    return d


class Plan:
    """A solved plan. Parameters: the firmware's defaults, overridden by keyword.
    split: solved in gait_plan_prepare and gait_plan_place, as the node does."""

    def __init__(self, split: bool = False, **overrides):
        unknown = set(overrides) - set(PARAM_FIELDS)
        if unknown:
            raise KeyError(f"unknown gait parameters: {sorted(unknown)}")
        p = defaults()
        p.update(overrides)
        v = np.array([p[f] for f in PARAM_FIELDS], dtype=np.float32)
        clamped = np.zeros_like(v)
        self.buf = ctypes.create_string_buffer(_lib().gait_shim_plan_size())
        self.flags = _lib().gait_shim_plan(self.buf, ptr(v), ptr(clamped), int(split))
        self.params = dict(zip(PARAM_FIELDS, clamped.astype(float)))
        self.params["n_steps"] = int(self.params["n_steps"])
        info = np.zeros(len(INFO_FIELDS) + 18, dtype=np.float32)
        _lib().gait_shim_info(self.buf, ptr(info))
        self.info = dict(zip(INFO_FIELDS, info[:len(INFO_FIELDS)].astype(float)))
        ss = info[len(INFO_FIELDS):].astype(float).reshape(3, 2, 3)
        # (x - p, v, a) at the start and end of each kind of single support
        self.ss = {k: {"start": ss[i, 0], "end": ss[i, 1]} for i, k in enumerate(SS_KINDS)}

    def eval(self, t) -> dict:
        """Every EVAL_FIELDS entry as an array over t (ints as int arrays)."""
        t = np.ascontiguousarray(np.atleast_1d(np.asarray(t, dtype=np.float32)))
        out = np.zeros((t.size, len(EVAL_FIELDS)), dtype=np.float32)
        _lib().gait_shim_eval(self.buf, ptr(t), t.size, ptr(out))
        res = {}
        for i, f in enumerate(EVAL_FIELDS):
            col = out[:, i].astype(float)
            res[f] = np.rint(col).astype(int) if f in INT_FIELDS else col
        res["t"] = t.astype(float)
        return res

    def ss_start(self, k: int) -> float:
        return float(_lib().gait_shim_ss_start(self.buf, k))

    def foothold(self, k: int) -> float:
        return float(_lib().gait_shim_foothold(self.buf, k))


def contact_defaults() -> dict:
    out = zeros(len(CONTACT_FIELDS))
    _lib().gait_shim_contact_defaults(ptr(out))
    return {"on_n": float(out[0]), "off_n": float(out[1]), "on_cycles": int(out[2]), "off_cycles": int(out[3])}


def contact_run(fz, in_contact=False, **params):
    """The touchdown detector over a force sequence: (state, event) arrays."""
    p = contact_defaults()
    p.update(params)
    pv = np.array([p["on_n"], p["off_n"], p["on_cycles"], p["off_cycles"]], dtype=np.float32)
    fz = floats(fz)
    state = np.zeros(fz.size, dtype=np.int32)
    event = np.zeros(fz.size, dtype=np.int32)
    _lib().gait_shim_contact_run(ptr(pv), int(bool(in_contact)), ptr(fz), fz.size, ptr(state),
                                 ptr(event))
    return state, event
