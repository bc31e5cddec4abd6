/* A flat C API over the floating-base model (firmware/core/fbd.h) for the
 * Python bindings (fbd.py beside it). Always the default robot model, so a
 * test compares the firmware's nominal numbers, not a copy made in Python. */
#include <string.h>

#include "fbd.h"
#include "shim_abi.h"

enum { FBD_SHIM_MODEL = 14 };

static const shim_abi_t k_abi[] = {
    { "model", FBD_SHIM_MODEL }, { "q", FBD_NDOF }, { "body_poses", 3 * FBD_NBODIES }, { "pose", 3 },
    { "mass_matrix", FBD_NDOF * FBD_NDOF }, { "jacobian", 3 * FBD_NDOF }, { "wrench", 6 },
};
SHIM_ABI(fbd_shim, k_abi)

/* The default robot_model_t, in the order of fbd.py MODEL_FIELDS, so a
 * test can hold the firmware's nominal numbers against docs/plant.md. */
void fbd_shim_model(float out[FBD_SHIM_MODEL])
{
    robot_model_t m;
    robot_model_default(&m);
    const float v[FBD_SHIM_MODEL] = { m.base_mass_kg, m.thigh_mass_kg, m.thigh_len_m, m.shank_mass_kg, m.shank_len_m,
                          m.foot_mass_kg, m.ankle_height_m, m.gravity_m_s2, m.sole_heel_m, m.sole_toe_m,
                          m.base_inertia_kgm2, m.thigh_inertia_kgm2, m.shank_inertia_kgm2,
                          m.foot_inertia_kgm2 };
    memcpy(out, v, sizeof(v));
}

/* out[7 * 3]: x, z, pitch per body */
void fbd_shim_body_poses(const float *q, float *out)
{
    robot_model_t m;
    fbd_pose_t p[FBD_NBODIES];
    robot_model_default(&m);
    fbd_body_poses(&m, q, p);
    for (int i = 0; i < FBD_NBODIES; ++i) {
        out[3 * i] = p[i].x_m;
        out[3 * i + 1] = p[i].z_m;
        out[3 * i + 2] = p[i].pitch_rad;
    }
}

void fbd_shim_foot_pose(const float *q, int leg, float *out)
{
    robot_model_t m;
    fbd_pose_t p;
    robot_model_default(&m);
    fbd_foot_pose(&m, q, leg, &p);
    out[0] = p.x_m;
    out[1] = p.z_m;
    out[2] = p.pitch_rad;
}

/* H row-major, 81 floats */
void fbd_shim_mass_matrix(const float *q, float *H)
{
    robot_model_t m;
    float h[FBD_NDOF][FBD_NDOF];
    robot_model_default(&m);
    fbd_mass_matrix(&m, q, h);
    memcpy(H, h, sizeof(h));
}

void fbd_shim_bias(const float *q, const float *qd, float *b)
{
    robot_model_t m;
    robot_model_default(&m);
    fbd_bias(&m, q, qd, b);
}

void fbd_shim_gravity(const float *q, float *g)
{
    robot_model_t m;
    robot_model_default(&m);
    fbd_gravity(&m, q, g);
}

/* wrench: fx, fz, my of the left then the right foot (6 floats), or NULL */
void fbd_shim_inverse_dynamics(const float *q, const float *qd, const float *qdd, const float *wrench,
                               float *out)
{
    robot_model_t m;
    fbd_wrench_t w[2];
    robot_model_default(&m);
    if (wrench) {
        for (int leg = 0; leg < 2; ++leg) {
            w[leg].fx_n = wrench[3 * leg];
            w[leg].fz_n = wrench[3 * leg + 1];
            w[leg].my_nm = wrench[3 * leg + 2];
        }
    }
    fbd_inverse_dynamics(&m, q, qd, qdd, wrench ? w : NULL, out);
}

/* J row-major, 27 floats */
void fbd_shim_foot_jacobian(const float *q, int leg, float *J)
{
    robot_model_t m;
    float j[3][FBD_NDOF];
    robot_model_default(&m);
    fbd_foot_jacobian(&m, q, leg, j);
    memcpy(J, j, sizeof(j));
}

void fbd_shim_foot_jdot_qd(const float *q, const float *qd, int leg, float *out)
{
    robot_model_t m;
    robot_model_default(&m);
    fbd_foot_jdot_qd(&m, q, qd, leg, out);
}
