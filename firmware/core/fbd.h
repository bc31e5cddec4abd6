/* Planar floating-base rigid-body model of the 9-DOF robot: the terms of
 * the paper's Eq. 1-3 for the walking controller (docs/model.md).
 *
 * q[FBD_NDOF]: 0 base x, 1 base z (the base CoM, at the hip axis), 2 base
 * pitch, 3..5 hip, knee, ankle of the left leg, 6..8 of the right. qd:
 * the base's world velocity (vx, vz, wy) and the joint rates. x forward, z
 * up, pitch positive about +y; joint q = pitch(child) - pitch(parent).
 *     H(q) qdd + b(q, qd) = S^T tau + sum over feet of J_foot^T w_foot
 * w_foot the ground-on-foot wrench (fx, fz, my about the ankle) as the
 * foot sensors report it. fbd_kin does the cycle's one forward pass; the
 * mass matrix, the inverse dynamics, the feet's Jacobians and J' q' come
 * from it.
 *
 * Pure: model and state in, result out. No division anywhere, so no state
 * makes the model singular; H is positive definite for positive masses
 * and inertias. The terms do not depend on the base's position or linear
 * velocity (tests/test_fbd.py holds them to the plant's).
 */
#ifndef BIPED_CORE_FBD_H
#define BIPED_CORE_FBD_H

#include "robot_model.h"

#ifdef __cplusplus
extern "C" {
#endif

#define FBD_NDOF 9
#define FBD_NBODIES 7
#define FBD_NBASE 3

enum { FBD_BASE_X = 0, FBD_BASE_Z = 1, FBD_BASE_PITCH = 2, FBD_JOINT0 = 3 };
enum {
    FBD_BODY_BASE = 0,
    FBD_BODY_THIGH_L = 1, FBD_BODY_SHANK_L = 2, FBD_BODY_FOOT_L = 3,
    FBD_BODY_THIGH_R = 4, FBD_BODY_SHANK_R = 5, FBD_BODY_FOOT_R = 6
};

typedef struct {
    real_t x_m, z_m, pitch_rad;
} fbd_pose_t;

/* Ground on foot, world axes, moment about the ankle (the F/T convention). */
typedef struct {
    real_t fx_n, fz_n, my_nm;
} fbd_wrench_t;

/* One body after the forward pass, relative to the base CoM (world axes), so
 * the moment arms stay exact to float however far the robot has walked. For
 * the base the proximal joint is its CoM. */
typedef struct {
    real_t th, sin_th, cos_th;   /* pitch */
    real_t r_x, r_z;             /* proximal joint from the parent's CoM */
    real_t s_x, s_z;             /* own CoM from the proximal joint */
    real_t p_x, p_z;             /* proximal joint */
    real_t c_x, c_z;             /* CoM */
} fbd_body_kin_t;

/* One configuration's forward pass, shared by the fbd_kin_* terms so that a
 * cycle pays the trigonometry of q once. The model must outlive it. */
typedef struct {
    const robot_model_t *model;
    real_t base_x_m, base_z_m;
    fbd_body_kin_t b[FBD_NBODIES];
} fbd_kin_t;

void fbd_kin(const robot_model_t *m, const real_t q[FBD_NDOF], fbd_kin_t *k);
void fbd_kin_foot_pose(const fbd_kin_t *k, int leg, fbd_pose_t *out);
void fbd_kin_mass_matrix(const fbd_kin_t *k, real_t H[FBD_NDOF][FBD_NDOF]);
void fbd_kin_inverse_dynamics(const fbd_kin_t *k, const real_t qd[FBD_NDOF], const real_t qdd[FBD_NDOF],
                              const fbd_wrench_t *foot_wrench /* [2] or NULL */, real_t out[FBD_NDOF]);
void fbd_kin_foot_jacobian(const fbd_kin_t *k, int leg, real_t J[3][FBD_NDOF]);
void fbd_kin_foot_jdot_qd(const fbd_kin_t *k, const real_t qd[FBD_NDOF], int leg, real_t out[3]);
/* Both feet's from one motion pass: out[leg]. */
void fbd_kin_feet_jdot_qd(const fbd_kin_t *k, const real_t qd[FBD_NDOF], real_t out[2][3]);

/* The same terms for a configuration of their own (a forward pass each);
 * the contracts below hold for both forms. */

/* CoM position and pitch of the 7 bodies. */
void fbd_body_poses(const robot_model_t *m, const real_t q[FBD_NDOF], fbd_pose_t out[FBD_NBODIES]);

/* Ankle point and foot pitch of one leg (LEG_LEFT / LEG_RIGHT). Here and
 * below, any other leg index gives zeros. */
void fbd_foot_pose(const robot_model_t *m, const real_t q[FBD_NDOF], int leg, fbd_pose_t *out);

/* H(q), symmetric positive definite, kg / kg.m / kg.m2. */
void fbd_mass_matrix(const robot_model_t *m, const real_t q[FBD_NDOF], real_t H[FBD_NDOF][FBD_NDOF]);

/* b(q, qd) = C(q, qd) qd + g(q). */
void fbd_bias(const robot_model_t *m, const real_t q[FBD_NDOF], const real_t qd[FBD_NDOF],
              real_t b[FBD_NDOF]);

/* g(q) alone: the generalized forces that hold the robot still against gravity. */
void fbd_gravity(const robot_model_t *m, const real_t q[FBD_NDOF], real_t g[FBD_NDOF]);

/* Recursive Newton-Euler: out = H qdd + b - sum J_foot^T w_foot; out[0..2] is
 * what the base needs from outside (zero for a motion the feet's wrenches make
 * possible). qd, qdd NULL for zero; foot_wrench NULL for no contact. */
void fbd_inverse_dynamics(const robot_model_t *m, const real_t q[FBD_NDOF], const real_t qd[FBD_NDOF],
                          const real_t qdd[FBD_NDOF], const fbd_wrench_t *foot_wrench /* [2] or NULL */,
                          real_t out[FBD_NDOF]);

/* Jacobian of (ankle x, ankle z, foot pitch) of one leg: 3 x 9. */
void fbd_foot_jacobian(const robot_model_t *m, const real_t q[FBD_NDOF], int leg,
                       real_t J[3][FBD_NDOF]);

/* Jdot qd of the same three rows: the ankle's and the foot's acceleration
 * for qdd = 0 (the foot pitch row is always 0). */
void fbd_foot_jdot_qd(const robot_model_t *m, const real_t q[FBD_NDOF], const real_t qd[FBD_NDOF],
                      int leg, real_t out[3]);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_CORE_FBD_H */
