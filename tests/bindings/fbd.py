"""ctypes bindings of the firmware's floating-base model (firmware/core/fbd.h
through fbd_shim.c in build/libfwapp.so), in numpy float64 arrays.
The model computes in float32: the arguments are narrowed on the way in."""
import ctypes

import numpy as np

from . import check_abi, floats, ptr, zeros
from . import lib as _any_lib

NDOF = 9
NBODIES = 7
LEFT, RIGHT = 0, 1
MODEL_FIELDS = ("base_mass_kg", "thigh_mass_kg", "thigh_len_m", "shank_mass_kg", "shank_len_m",
                "foot_mass_kg", "ankle_height_m", "gravity_m_s2", "sole_heel_m", "sole_toe_m",
                "base_inertia_kgm2", "thigh_inertia_kgm2", "shank_inertia_kgm2", "foot_inertia_kgm2")



def lib():
    return check_abi(_any_lib(), "fbd_shim", {"model": len(MODEL_FIELDS), "q": NDOF, "body_poses": 3 * NBODIES,
                                               "pose": 3, "mass_matrix": NDOF * NDOF, "jacobian": 3 * NDOF,
                                               "wrench": 6})


def model() -> dict:
    out = zeros(len(MODEL_FIELDS))
    lib().fbd_shim_model(ptr(out))
    return dict(zip(MODEL_FIELDS, out.astype(float)))


def body_poses(q):
    """(7, 3): CoM x, z and pitch of base, thigh_l, shank_l, foot_l, thigh_r, shank_r, foot_r."""
    q = floats(q, NDOF)
    out = zeros(3 * NBODIES)
    lib().fbd_shim_body_poses(ptr(q), ptr(out))
    return out.astype(float).reshape(NBODIES, 3)


def foot_pose(q, leg):
    """Ankle x, z and foot pitch."""
    q = floats(q, NDOF)
    out = zeros(3)
    lib().fbd_shim_foot_pose(ptr(q), ctypes.c_int(leg), ptr(out))
    return out.astype(float)


def mass_matrix(q):
    q = floats(q, NDOF)
    out = zeros(NDOF * NDOF)
    lib().fbd_shim_mass_matrix(ptr(q), ptr(out))
    return out.astype(float).reshape(NDOF, NDOF)


def bias(q, qd):
    q, qd = floats(q, NDOF), floats(qd, NDOF)
    out = zeros(NDOF)
    lib().fbd_shim_bias(ptr(q), ptr(qd), ptr(out))
    return out.astype(float)


def gravity(q):
    q = floats(q, NDOF)
    out = zeros(NDOF)
    lib().fbd_shim_gravity(ptr(q), ptr(out))
    return out.astype(float)


def inverse_dynamics(q, qd, qdd, wrench=None):
    """wrench: ((fx, fz, my) left, (fx, fz, my) right), ground on foot at the ankle, or None."""
    q, qd, qdd = floats(q, NDOF), floats(qd, NDOF), floats(qdd, NDOF)
    w = None if wrench is None else floats(wrench, 6)
    out = zeros(NDOF)
    lib().fbd_shim_inverse_dynamics(ptr(q), ptr(qd), ptr(qdd), None if w is None else ptr(w), ptr(out))
    return out.astype(float)


def foot_jacobian(q, leg):
    q = floats(q, NDOF)
    out = zeros(3 * NDOF)
    lib().fbd_shim_foot_jacobian(ptr(q), ctypes.c_int(leg), ptr(out))
    return out.astype(float).reshape(3, NDOF)


def foot_jdot_qd(q, qd, leg):
    q, qd = floats(q, NDOF), floats(qd, NDOF)
    out = zeros(3)
    lib().fbd_shim_foot_jdot_qd(ptr(q), ptr(qd), ctypes.c_int(leg), ptr(out))
    return out.astype(float)


def forward_dynamics(q, qd, tau, wrench=None):
    """qdd from H qdd = S^T tau + J^T w - b, solved in float64 from the model's terms."""
    tau = np.asarray(tau, dtype=float)
    rhs = np.concatenate([np.zeros(3), tau]) - inverse_dynamics(q, qd, np.zeros(NDOF), wrench)
    return np.linalg.solve(mass_matrix(q), rhs)
