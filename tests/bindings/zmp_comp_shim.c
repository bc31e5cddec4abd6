/* A flat C API over the ZMP compensator (firmware/core/zmp_comp.h) for the
 * Python bindings (zmp_comp.py beside it): default parameters but for the
 * switches a test sets; the state lives in a caller's buffer. Floats in
 * and out, in either build of the compensator (float, or Q16.16 with
 * REAL_Q16: build/q16/libfwapp.so). */
#include "shim_abi.h"
#include "zmp_comp.h"

static const shim_abi_t k_abi[] = {
    { "defaults", 8 }, { "inputs", 11 }, { "out", 6 },
};
SHIM_ABI(zc_shim, k_abi)

/* 1 in the Q16.16 build. */
int zc_shim_q16(void)
{
#ifdef REAL_Q16
    return 1;
#else
    return 0;
#endif
}

int zc_shim_state_size(void)
{
    return (int)sizeof(zc_state_t);
}

void zc_shim_reset(void *state)
{
    zc_reset((zc_state_t *)state);
}

/* params: enabled, form, k_gain; defaults out: zdd_max, fz_min, m_total,
 * dz_min, dz_max, return_s, band, dt (8 floats). */
void zc_shim_defaults(float *out)
{
    zc_params_t p;
    robot_model_t m;
    robot_model_default(&m);
    zc_params_default(&p, &m);
    out[0] = qr_to_real(p.zdd_max_m_s2);
    out[1] = qr_to_real(p.fz_min_n);
    out[2] = qr_to_real(p.m_total_kg);
    out[3] = qr_to_real(p.dz_min_m);
    out[4] = qr_to_real(p.dz_max_m);
    out[5] = qr_to_real(p.return_s);
    out[6] = qr_to_real(p.band_m);
    out[7] = qr_dt_to_real(p.dt_s);
}

static void load(zc_params_t *p, int enabled, int form, float k_gain)
{
    robot_model_t m;
    robot_model_default(&m);
    zc_params_default(p, &m);
    /* enabled bit 1: act on the heel side too (the default watches it only);
     * bit 2: the planned lift (the default is Eq. 13 as written) */
    p->act_on_heel = (enabled & 2) != 0;
    p->lift = (enabled & 4) != 0 ? ZC_LIFT_PLANNED : ZC_LIFT_PAPER;
    enabled &= 1;
    p->enabled = enabled;
    p->form = form;
    p->k_gain = qr_from_real(k_gain);
    (void)zc_params_clamp(p);   /* as the node holds its tables (fw_config_hold_modules) */
}

/* in: zmp_valid, zmp_rel, base_rel, base_xdd, base_z, swing_rel, swing_z,
 * swing_xdd, swing_zdd, fz_total, single_support (11 floats).
 * out: dz, dzd, dzdd, e_acc, mode, flags (6 floats). */
static void unpack(const float *v, zc_input_t *in)
{
    in->zmp_valid = v[0] != 0.0f;
    in->zmp_rel_m = qr_from_real(v[1]);
    in->base_rel_m = qr_from_real(v[2]);
    in->base_xdd_m_s2 = qr_from_real(v[3]);
    in->base_z_m = qr_from_real(v[4]);
    in->swing_rel_m = qr_from_real(v[5]);
    in->swing_z_m = qr_from_real(v[6]);
    in->swing_xdd_m_s2 = qr_from_real(v[7]);
    in->swing_zdd_m_s2 = qr_from_real(v[8]);
    in->fz_total_n = qr_from_real(v[9]);
    in->single_support = v[10] != 0.0f;
}

void zc_shim_step(int enabled, int form, float k_gain, const float *inv, void *state, float *out)
{
    zc_params_t p;
    zc_input_t in;
    zc_out_t o;
    load(&p, enabled, form, k_gain);
    unpack(inv, &in);
    zc_step(&p, (zc_state_t *)state, &in, &o);
    out[0] = qr_to_real(o.dz_m);
    out[1] = qr_to_real(o.dzd_m_s);
    out[2] = qr_to_real(o.dzdd_m_s2);
    out[3] = qr_to_real(o.e_acc_m_s2);
    out[4] = (float)o.mode;
    out[5] = (float)o.flags;
}

float zc_shim_e_acc(int form, const float *inv, float boundary, unsigned *flags)
{
    zc_params_t p;
    zc_input_t in;
    load(&p, 1, form, 1.0f);
    unpack(inv, &in);
    return qr_to_real(zc_e_acc(&p, &in, qr_from_real(boundary), flags));
}

/* zc_may_act over zc_gate_t's five facts, in its order. */
int zc_shim_may_act(int planned_single, int swing_down, int stepping, int balance_dcm, int dcm_beyond)
{
    const zc_gate_t g = { planned_single, swing_down, stepping, balance_dcm, dcm_beyond };
    return zc_may_act(&g);
}

/* zc_lift_fits on the defaults with the stroke and the rate given. */
int zc_shim_lift_fits(float dz_max_m, float zdd_max_m_s2, float ss_left_s)
{
    zc_params_t p;
    load(&p, 1, ZC_FORM_FORCE, 1.0f);
    p.dz_max_m = qr_from_real(dz_max_m);
    p.zdd_max_m_s2 = qr_from_real(zdd_max_m_s2);
    (void)zc_params_clamp(&p);
    return zc_lift_fits(&p, qr_from_real(ss_left_s));
}
