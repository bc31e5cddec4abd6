/* A flat C API over the walking controller (firmware/core/walk_ctrl.h) for
 * the Python bindings (walk.py beside it): default parameters, except for
 * the switches a test sets; the controller's state lives in a caller's
 * buffer. */
#include <string.h>

#include "shim_abi.h"
#include "walk_ctrl.h"

enum { WALK_SHIM_PARAMS = 14, WALK_SHIM_OUT = 38 };

static const shim_abi_t k_abi[] = {
    { "params", WALK_SHIM_PARAMS }, { "q", FBD_NDOF }, { "wrench", 6 }, { "ref_base", 9 },
    { "ref_foot", 18 }, { "out", WALK_SHIM_OUT },
};
SHIM_ABI(walk_shim, k_abi)

int walk_shim_state_size(void)
{
    return (int)sizeof(walk_state_t);
}

/* The default parameters a test needs: base_mass[3], base_stiffness[3],
 * base_zeta, foot_stiffness[3], foot_zeta, foot_zeta_contact,
 * foot_damping_cap, dt (14 floats). */
void walk_shim_params(float *out)
{
    walk_params_t p;
    walk_params_default(&p);
    const float v[WALK_SHIM_PARAMS] = { p.base_mass[0], p.base_mass[1], p.base_mass[2], p.base_stiffness[0],
                          p.base_stiffness[1], p.base_stiffness[2], p.base_zeta, p.foot_stiffness[0],
                          p.foot_stiffness[1], p.foot_stiffness[2], p.foot_zeta, p.foot_zeta_contact,
                          p.foot_damping_cap, p.dt_s };
    memcpy(out, v, sizeof(v));
}

void walk_shim_reset(void *state)
{
    walk_state_reset((walk_state_t *)state);
}

/* ref_base[9], ref_foot[2][9]: x, z, pitch, rates, accelerations; wrench[2][3]: fx, fz, my.
 * out (WALK_SHIM_OUT floats): tau[6], base_acc[3], foot_acc[2][3], support wrench[3], support
 * leg, flags, foot_mass[2][3], foot_damping[2][3], free_wrench[2][3]. Returns the count written. */
int walk_shim_step(int modulation, const float *q, const float *qd, const float *wrench, const int *contact,
                    const float *ref_base, const float *ref_foot, const int *roles, const float *load,
                    float base_zdd_extra, void *state, float *out)
{
    walk_params_t p;
    walk_params_default(&p);
    p.modulation = modulation;
    gait_ref_t ref;
    memset(&ref, 0, sizeof(ref));
    gait_state_t *dst[3] = { &ref.base, &ref.foot[0], &ref.foot[1] };
    for (int i = 0; i < 3; ++i) {
        const float *src = i == 0 ? ref_base : &ref_foot[9 * (i - 1)];
        dst[i]->x_m = src[0];
        dst[i]->z_m = src[1];
        dst[i]->pitch_rad = src[2];
        dst[i]->xd_m_s = src[3];
        dst[i]->zd_m_s = src[4];
        dst[i]->pitchd_rad_s = src[5];
        dst[i]->xdd_m_s2 = src[6];
        dst[i]->zdd_m_s2 = src[7];
        dst[i]->pitchdd_rad_s2 = src[8];
    }
    walk_input_t in;
    memcpy(in.q, q, sizeof(in.q));
    memcpy(in.qd, qd, sizeof(in.qd));
    for (int leg = 0; leg < 2; ++leg) {
        in.foot[leg].fx_n = wrench[3 * leg];
        in.foot[leg].fz_n = wrench[3 * leg + 1];
        in.foot[leg].my_nm = wrench[3 * leg + 2];
        in.contact[leg] = contact[leg];
        in.roles.role[leg] = roles[leg];
        in.roles.load_n[leg] = load[leg];
    }
    in.ref = &ref;
    in.base_dz_m = in.base_dzd_m_s = R(0.0f);
    in.base_dzdd_m_s2 = base_zdd_extra;
    walk_out_t o;
    walk_ctrl_step(&p, (walk_state_t *)state, &in, &o);
    float *w = out;
    for (int k = 0; k < 6; ++k) *w++ = o.tau_nm[k];
    for (int a = 0; a < 3; ++a) *w++ = o.base_acc_cmd[a];
    for (int leg = 0; leg < 2; ++leg)
        for (int a = 0; a < 3; ++a) *w++ = o.foot_acc_cmd[leg][a];
    *w++ = o.support_wrench.fx_n;
    *w++ = o.support_wrench.fz_n;
    *w++ = o.support_wrench.my_nm;
    *w++ = (float)o.support_leg;
    *w++ = (float)o.flags;
    for (int leg = 0; leg < 2; ++leg)
        for (int a = 0; a < 3; ++a) *w++ = o.foot_mass[leg][a];
    for (int leg = 0; leg < 2; ++leg)
        for (int a = 0; a < 3; ++a) *w++ = o.foot_damping[leg][a];
    for (int leg = 0; leg < 2; ++leg) {
        *w++ = o.free_wrench[leg].fx_n;
        *w++ = o.free_wrench[leg].fz_n;
        *w++ = o.free_wrench[leg].my_nm;
    }
    return (int)(w - out);
}
