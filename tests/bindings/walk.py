"""ctypes bindings of the walking controller (firmware/core/walk_ctrl.h
through walk_shim.c in build/libfwapp.so), with a rigid-contact
reference: the robot's accelerations for given torques when the supporting
feet cannot move, from the firmware's own model terms solved in float64."""
import ctypes

import numpy as np

from . import AbiMismatch, check_abi, fbd, floats, ints, ptr, zeros
from . import lib as _any_lib

SUPPORT, SWING, ACCEPT = 0, 1, 2
PARAMS = 14
OUT_FIELDS = 38


def lib():
    return check_abi(_any_lib(), "walk_shim", {"params": PARAMS, "q": fbd.NDOF, "wrench": 6, "ref_base": 9,
                                                "ref_foot": 18, "out": OUT_FIELDS})


def params() -> dict:
    out = zeros(PARAMS)
    lib().walk_shim_params(ptr(out))
    o = out.astype(float)
    return {"base_mass": o[0:3], "base_stiffness": o[3:6], "base_zeta": o[6], "foot_stiffness": o[7:10],
            "foot_zeta": o[10], "foot_zeta_contact": o[11], "foot_damping_cap": o[12], "dt": o[13]}


def base_apparent_inertia(q):
    """Diagonal of the base's apparent inertia with both feet held: 1 /
    diag(P), P = H^-1 - H^-1 J^T (J H^-1 J^T)^-1 J H^-1."""
    H = fbd.mass_matrix(q)
    Hi = np.linalg.inv(H)
    J = np.vstack([fbd.foot_jacobian(q, fbd.LEFT), fbd.foot_jacobian(q, fbd.RIGHT)])
    P = Hi - Hi @ J.T @ np.linalg.inv(J @ Hi @ J.T) @ J @ Hi
    return 1.0 / np.diag(P)[:3]


class Controller:
    """One walk_ctrl instance: its state persists between steps."""

    def __init__(self, modulation=True):
        self.modulation = int(modulation)
        self.state = ctypes.create_string_buffer(lib().walk_shim_state_size())
        lib().walk_shim_reset(self.state)

    def step(self, q, qd, wrench, contact, ref_base, ref_foot, roles, load=(0.0, 0.0), zdd_extra=0.0):
        q, qd, w = floats(q, fbd.NDOF), floats(qd, fbd.NDOF), floats(wrench, 6)
        c, r = ints(contact, 2), ints(roles, 2)
        rb, rf, ld = floats(ref_base, 9), floats(ref_foot, 18), floats(load, 2)
        out = zeros(OUT_FIELDS)
        n = lib().walk_shim_step(ctypes.c_int(self.modulation), ptr(q), ptr(qd), ptr(w), ptr(c), ptr(rb), ptr(rf),
                                 ptr(r), ptr(ld), ctypes.c_float(zdd_extra), self.state, ptr(out))
        if n != OUT_FIELDS:
            raise AbiMismatch(f"walk_shim_step wrote {n} values, the bindings read {OUT_FIELDS}")
        o = out.astype(float)
        return {"tau": o[0:6], "base_acc": o[6:9], "foot_acc": o[9:15].reshape(2, 3),
                "support_wrench": o[15:18], "support_leg": int(o[18]), "flags": int(o[19]),
                "foot_mass": o[20:26].reshape(2, 3), "foot_damping": o[26:32].reshape(2, 3),
                "free_wrench": o[32:38].reshape(2, 3)}


def constrained_accel(q, qd, tau, fixed_legs, wrench=None):
    """qdd and the fixed feet's wrenches from H qdd + b = S^T tau + J^T w (+
    the other feet's given wrenches), J_fixed qdd + Jdot qd = 0."""
    H = fbd.mass_matrix(q)
    rhs = np.concatenate([np.zeros(3), np.asarray(tau, float)]) - fbd.inverse_dynamics(q, qd, np.zeros(9), wrench)
    Js = [fbd.foot_jacobian(q, leg) for leg in fixed_legs]
    n = 3 * len(Js)
    A = np.zeros((9 + n, 9 + n))
    A[:9, :9] = H
    b = np.zeros(9 + n)
    b[:9] = rhs
    for i, (leg, J) in enumerate(zip(fixed_legs, Js)):
        A[:9, 9 + 3 * i:12 + 3 * i] = -J.T
        A[9 + 3 * i:12 + 3 * i, :9] = J
        b[9 + 3 * i:12 + 3 * i] = -fbd.foot_jdot_qd(q, qd, leg)
    x = np.linalg.solve(A, b)
    return x[:9], x[9:].reshape(-1, 3)
