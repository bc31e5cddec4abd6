/* A flat C API over the sensed ZMP (firmware/core/zmp.h) and the base state
 * estimator (firmware/core/estimator.h) for the Python bindings
 * (estimator.py beside it). Parameters travel as float arrays in the order of
 * the *_PARAM_FIELDS lists there; the defaults come from the firmware, so a
 * test exercises the firmware's numbers, not a copy made in Python. The
 * batch functions run a whole recorded session in one call. */
#include <stddef.h>
#include <string.h>

#include "estimator.h"
#include "shim_abi.h"
#include "zmp.h"

/* ---------------------------------------------------------------- ZMP */

#define ZMP_SHIM_NPARAMS 8

void zmp_shim_params_default(float out[ZMP_SHIM_NPARAMS])
{
    robot_model_t m;
    zmp_params_t p;
    robot_model_default(&m);
    zmp_params_default(&p, &m);
    const float v[ZMP_SHIM_NPARAMS] = { p.foot_min_n, p.total_min_n, p.sole_heel_m, p.sole_toe_m,
                                        p.cop_margin_m, p.force_max_n, p.moment_max_nm, p.pos_max_m };
    memcpy(out, v, sizeof(v));
}

static void zmp_params_from(const float *in, zmp_params_t *p)
{
    robot_model_t m;
    robot_model_default(&m);
    zmp_params_default(p, &m);
    if (in) {
        p->foot_min_n = in[0];
        p->total_min_n = in[1];
        p->sole_heel_m = in[2];
        p->sole_toe_m = in[3];
        p->cop_margin_m = in[4];
        p->force_max_n = in[5];
        p->moment_max_nm = in[6];
        p->pos_max_m = in[7];
    }
}

/* n samples. feet: per sample 10 floats, (fx, fz, my, ankle_x, ankle_z) of
 * the left then the right foot. out: per sample (x, fz_total, cop_l, cop_r).
 * flags: per sample (valid, feet, saturated, bad_input). params may be NULL. */
void zmp_shim_sense(int n, const float *params, const float *feet, float *out, int *flags)
{
    zmp_params_t p;
    zmp_params_from(params, &p);
    (void)zmp_params_clamp(&p);   /* as the node holds its tables (fw_config_hold_modules) */
    for (int k = 0; k < n; ++k) {
        const float *f = &feet[10 * k];
        zmp_foot_t ft[2];
        zmp_result_t r;
        for (int leg = 0; leg < 2; ++leg) {
            ft[leg].fx_n = f[5 * leg];
            ft[leg].fz_n = f[5 * leg + 1];
            ft[leg].my_nm = f[5 * leg + 2];
            ft[leg].ankle_x_m = f[5 * leg + 3];
            ft[leg].ankle_z_m = f[5 * leg + 4];
        }
        zmp_sense(&p, ft, &r);
        out[4 * k] = r.x_m;
        out[4 * k + 1] = r.fz_total_n;
        out[4 * k + 2] = r.cop_x_m[LEG_LEFT];
        out[4 * k + 3] = r.cop_x_m[LEG_RIGHT];
        flags[4 * k] = r.valid;
        flags[4 * k + 1] = (int)r.feet;
        flags[4 * k + 2] = r.saturated;
        flags[4 * k + 3] = r.bad_input;
    }
}

/* zmp_relative of a result given as (x, valid). */
float zmp_shim_relative(float x, int valid, float ankle_x)
{
    zmp_result_t r;
    memset(&r, 0, sizeof(r));
    r.x_m = x;
    r.valid = valid;
    return zmp_relative(&r, ankle_x);
}

/* ---------------------------------------------------------------- estimator */

#define EST_SHIM_NPARAMS 9
/* Inputs per cycle: q[6], qd[6], pitch, pitch rate, ax, az, fz_l, fz_r. */
#define EST_SHIM_NIN 18
/* Outputs per cycle: base x, z, pitch, vx, vz, wy, ax, az, ankle x l, z l, x r, z r. */
#define EST_SHIM_NOUT 12

static const shim_abi_t k_abi[] = {
    { "zmp_params", ZMP_SHIM_NPARAMS }, { "zmp_feet", 10 }, { "zmp_out", 4 }, { "zmp_flags", 4 },
    { "est_params", EST_SHIM_NPARAMS }, { "est_in", EST_SHIM_NIN }, { "est_out", EST_SHIM_NOUT },
    { "est_flags", 2 },
};
SHIM_ABI(est_shim, k_abi)

typedef struct {
    est_params_t p;
    est_t e;
} est_shim_t;

size_t est_shim_size(void) { return sizeof(est_shim_t); }

void est_shim_params_default(float out[EST_SHIM_NPARAMS])
{
    est_params_t p;
    est_params_default(&p);
    const float v[EST_SHIM_NPARAMS] = { p.dt_s, p.sole_rest_z_m, p.pad_compliance_m_per_n,
                                        (float)p.pivot_on_sole, p.blend_min_n, p.vel_blend, p.pos_max_m,
                                        p.vel_max_m_s, p.acc_max_m_s2 };
    memcpy(out, v, sizeof(v));
}

/* params: the fields of est_shim_params_default, or NULL for the defaults. */
void est_shim_init(void *buf, const float *params, const float *q0, float pitch0)
{
    est_shim_t *s = buf;
    est_params_default(&s->p);
    if (params) {
        s->p.dt_s = params[0];
        s->p.sole_rest_z_m = params[1];
        s->p.pad_compliance_m_per_n = params[2];
        s->p.pivot_on_sole = params[3] != 0.0f;
        s->p.blend_min_n = params[4];
        s->p.vel_blend = params[5];
        s->p.pos_max_m = params[6];
        s->p.vel_max_m_s = params[7];
        s->p.acc_max_m_s2 = params[8];
    }
    (void)est_params_clamp(&s->p);   /* as the node holds its tables */
    est_init(&s->e, &s->p, q0, pitch0);
}

static void output_to(const est_output_t *o, float *out, int *flags)
{
    const float v[EST_SHIM_NOUT] = { o->base_x_m, o->base_z_m, o->pitch_rad, o->vx_m_s, o->vz_m_s, o->wy_rad_s,
                                     o->ax_m_s2, o->az_m_s2, o->ankle_x_m[LEG_LEFT], o->ankle_z_m[LEG_LEFT],
                                     o->ankle_x_m[LEG_RIGHT], o->ankle_z_m[LEG_RIGHT] };
    memcpy(out, v, sizeof(v));
    if (flags) {
        flags[0] = (int)o->support;
        flags[1] = (int)o->bad_inputs;
    }
}

void est_shim_output(const void *buf, float *out, int *flags)
{
    const est_shim_t *s = buf;
    output_to(est_output(&s->e), out, flags);
}

/* n cycles. in: n * 18 floats; support: n ints (EST_SUPPORT_* bits, any int
 * so a test can pass bad ones); out: n * 12 floats; flags: n * 2 ints
 * (support used, bad-input bits), or NULL. */
void est_shim_run(void *buf, int n, const float *in, const int *support, float *out, int *flags)
{
    est_shim_t *s = buf;
    for (int k = 0; k < n; ++k) {
        const float *v = &in[EST_SHIM_NIN * k];
        est_input_t x;
        for (int j = 0; j < ROBOT_NUM_JOINTS; ++j) {
            x.q_rad[j] = v[j];
            x.qd_rad_s[j] = v[ROBOT_NUM_JOINTS + j];
        }
        x.pitch_rad = v[12];
        x.pitch_rate_rad_s = v[13];
        x.imu_ax_m_s2 = v[14];
        x.imu_az_m_s2 = v[15];
        x.foot_fz_n[LEG_LEFT] = v[16];
        x.foot_fz_n[LEG_RIGHT] = v[17];
        x.support = (unsigned)support[k];
        est_update(&s->e, &s->p, &x);
        output_to(est_output(&s->e), &out[EST_SHIM_NOUT * k], flags ? &flags[2 * k] : NULL);
    }
}

/* n samples of the contact guess, each from the previous one, starting
 * from prev. fz: n * 2 floats; out: n ints. */
void est_shim_contact(int n, unsigned prev, const float *fz, float on_n, float off_n, int *out)
{
    for (int k = 0; k < n; ++k) {
        prev = est_contact_from_forces(prev, &fz[2 * k], on_n, off_n);
        out[k] = (int)prev;
    }
}
