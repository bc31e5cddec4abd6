"""ctypes bindings of the balance modules beyond the paper (firmware/core
dcm.h and step_adjust.h through balance_shim.c in build/libfwapp.so)."""
import ctypes

import numpy as np

from . import check_abi, floats, ptr, zeros
from . import lib as _any_lib

DCM_IN = ("x", "xd", "x_ref", "xd_ref", "xdd_ref", "u", "cop_lo", "cop_hi")
DCM_OUT = ("xi", "xi_ref", "cop_ref", "cop_cmd", "xdd_cmd", "saturated")
SA_PARAMS = ("enabled", "omega", "sole_ahead", "sole_behind", "step_gain_ahead", "step_gain_behind", "deadband",
             "step_min", "step_max", "long_step", "n_step", "swing_speed_max", "follow", "rate_max", "acc_max", "freeze",
             "filter", "touchdown_lead", "timing", "time_rate_max", "time_rate_min", "time_rate_slew",
             "swing_height", "swing_com_ratio", "dt", "st_candidates", "st_w_time", "st_w_step", "st_w_offset")
REF = ("segment", "step", "swing_leg", "phase_time", "phase_duration", "base_x", "base_xd", "foot_l_x",
       "foot_l_xd", "foot_l_xdd", "foot_r_x", "foot_r_xd", "foot_r_xdd", "foothold_l", "foothold_r", "liftoff",
       "support_x", "swing_com_x", "base_xdd", "foot_l_z", "foot_l_zd", "foot_r_z", "foot_r_zd", "foothold_z")
SA_STATE = ("off_l", "off_r", "base_off", "delta", "delta_rate", "xi_err", "xi_err_land", "step", "swing_leg",
            "limited", "target", "phase", "time_rate", "remaining", "warped", "steps_needed", "time_skip")
SWING_SHAPE = ("q", "dq", "ddq", "beta", "dbeta", "ddbeta")
DCM_PARAMS = ("omega", "gain", "cop_rate")
ST_PARAMS = ("candidates", "w_time", "w_step", "w_offset")
ST_IN = ("err", "sole", "omega", "gain", "deadband", "planned", "soonest", "latest", "foot", "move",
         "offset_lo", "offset_hi")
ST_OUT = ("land", "offset", "uncaptured", "cost")
CAP_IN = ("omega", "sole", "step", "step_time")
CAP_STEPS_MAX = 4
SEG_SS = 1


def lib():
    return check_abi(_any_lib(), "balance_shim", {"dcm_in": len(DCM_IN), "dcm_out": len(DCM_OUT),
                                                   "dcm_params": len(DCM_PARAMS), "sa_params": len(SA_PARAMS),
                                                   "sa_ref": len(REF), "sa_state": len(SA_STATE), "sa_base": 4,
                                                   "swing_shape": len(SWING_SHAPE), "st_params": len(ST_PARAMS),
                                                   "st_in": len(ST_IN), "st_out": len(ST_OUT),
                                                   "cap_in": len(CAP_IN), "cap_regions": CAP_STEPS_MAX + 1})


def dcm_defaults() -> dict:
    out = zeros(len(DCM_PARAMS))
    lib().dcm_shim_defaults(ptr(out))
    return dict(zip(DCM_PARAMS, out.astype(float)))


class DcmState:
    """The law's memory (the last commanded CoP), for rate-limited calls."""

    def __init__(self):
        self.buf = ctypes.create_string_buffer(lib().dcm_shim_state_size())
        lib().dcm_shim_reset(self.buf)


def dcm_step(omega: float, gain: float, state: DcmState | None = None, cop_rate: float = 2.0, **inputs) -> dict:
    """One call; without a state the call has no memory (no rate limit)."""
    x = floats([inputs.get(k, 0.0) for k in DCM_IN])
    out = zeros(len(DCM_OUT))
    lib().dcm_shim_step(ctypes.c_float(omega), ctypes.c_float(gain), ctypes.c_float(cop_rate),
                        state.buf if state else None, ptr(x), ptr(out))
    return dict(zip(DCM_OUT, out.astype(float)))


def swing_shape(c: float) -> dict:
    out = zeros(len(SWING_SHAPE))
    lib().sa_shim_swing_shape(ctypes.c_float(c), ptr(out))
    return dict(zip(SWING_SHAPE, out.astype(float)))


def sa_defaults() -> dict:
    out = zeros(len(SA_PARAMS))
    lib().sa_shim_defaults(ptr(out))
    return dict(zip(SA_PARAMS, out.astype(float)))


class Stepper:
    """One step_adjust state on the gait module's default plan."""

    def __init__(self, **params):
        p = sa_defaults()
        p.update(params)
        self.params = p
        self._p = floats([p[k] for k in SA_PARAMS])
        self._state = ctypes.create_string_buffer(lib().sa_shim_state_size())
        self._plan = ctypes.create_string_buffer(lib().sa_shim_plan_size())
        lib().sa_shim_reset(self._state)
        lib().sa_shim_plan_default(self._plan)

    def step(self, t_s: float, base_x: float, base_xd: float, contact=(0, 0)) -> tuple[dict, dict, dict]:
        """(nominal reference, adjusted reference, state) of one cycle at gait
        time t_s; contact: the touchdown detectors (left, right)."""
        nom = zeros(len(REF))
        adj = zeros(len(REF))
        st = zeros(len(SA_STATE))
        base = floats([base_x, base_xd, float(contact[0]), float(contact[1])])
        lib().sa_shim_step(ptr(self._p), self._state, self._plan, ctypes.c_float(t_s),
                           ptr(base), ptr(nom), ptr(adj),
                           ptr(st))
        return dict(zip(REF, nom.astype(float))), dict(zip(REF, adj.astype(float))), \
            dict(zip(SA_STATE, st.astype(float)))


def st_defaults() -> dict:
    out = zeros(len(ST_PARAMS))
    lib().st_shim_defaults(ptr(out))
    return dict(zip(ST_PARAMS, out.astype(float)))


def st_plan(params: dict | None = None, **inputs) -> dict:
    """One call of the step-timing plan (step_timing.h); params over its defaults."""
    p = {**st_defaults(), **(params or {})}
    out = zeros(len(ST_OUT))
    lib().st_shim_plan(ptr(floats([p[k] for k in ST_PARAMS])), ptr(floats([inputs[k] for k in ST_IN])), ptr(out))
    return dict(zip(ST_OUT, out.astype(float)))


def st_predicted_error(err: float, sole: float, omega: float, t: float) -> float:
    f = lib().st_shim_predicted_error
    f.restype = ctypes.c_float
    return float(f(*(ctypes.c_float(v) for v in (err, sole, omega, t))))


def cap_regions(**inputs) -> list[float]:
    """d_0 .. d_CAP_STEPS_MAX of capture.h."""
    out = zeros(CAP_STEPS_MAX + 1)
    lib().cap_shim_regions(ptr(floats([inputs[k] for k in CAP_IN])), ptr(out))
    return out.astype(float).tolist()


def cap_steps_needed(offset: float, **inputs) -> int:
    return int(lib().cap_shim_steps_needed(ptr(floats([inputs[k] for k in CAP_IN])), ctypes.c_float(offset)))
