/* A flat C API over the gait planner (firmware/core/gait.h) for the Python
 * bindings (gait.py beside it). The plan lives in a caller-owned buffer of
 * gait_shim_plan_size() bytes; parameters and results travel as float
 * arrays in the orders of gait.py's PARAM_FIELDS and EVAL_FIELDS, so a
 * test sees the firmware's own numbers, not a copy made in Python. */
#include <stddef.h>
#include <string.h>

#include "gait.h"
#include "shim_abi.h"

#define NPARAMS 20
#define NSTATE 9
#define NEVAL (9 + 3 * NSTATE + 5 + 7)
#define NINFO (10 + 3 * 6)
#define NCONTACT 4

static const shim_abi_t k_abi[] = {
    { "params", NPARAMS }, { "eval", NEVAL }, { "info", NINFO }, { "contact_params", NCONTACT },
};
SHIM_ABI(gait_shim, k_abi)

size_t gait_shim_plan_size(void) { return sizeof(gait_plan_t); }

static void params_to_array(const gait_params_t *p, float *v)
{
    const float a[NPARAMS] = { p->t_init_s, p->t_ss_s, p->t_ds_s, p->t_final_s, p->step_len_m, p->base_z_m,
                               p->base_z_start_m, p->base_x_start_m, p->foot_x_start_m, p->clearance_m,
                               p->touchdown_depth_m, p->pad_thickness_m, p->ankle_height_m, p->base_mass_kg,
                               p->swing_mass_kg, p->swing_com_ratio, p->swing_com_dx_m, p->swing_com_dz_m,
                               p->gravity_m_s2,
                               (float)p->n_steps };
    memcpy(v, a, sizeof(a));
}

/* params[NPARAMS]; the last is n_steps (an integer, exact in a float). */
void gait_shim_defaults(float *params)
{
    gait_params_t p;
    gait_params_default(&p);
    params_to_array(&p, params);
}

/* Returns gait_plan's flags; clamped holds the parameters as the plan
 * uses them (may be NULL). split: the plan in its two parts
 * (gait_plan_prepare with the start fields poisoned, then gait_plan_place). */
unsigned gait_shim_plan(void *plan, const float *v, float *clamped, int split)
{
    gait_params_t p;
    unsigned flags;
    p.t_init_s = v[0];
    p.t_ss_s = v[1];
    p.t_ds_s = v[2];
    p.t_final_s = v[3];
    p.step_len_m = v[4];
    p.base_z_m = v[5];
    p.base_z_start_m = v[6];
    p.base_x_start_m = v[7];
    p.foot_x_start_m = v[8];
    p.clearance_m = v[9];
    p.touchdown_depth_m = v[10];
    p.pad_thickness_m = v[11];
    p.ankle_height_m = v[12];
    p.base_mass_kg = v[13];
    p.swing_mass_kg = v[14];
    p.swing_com_ratio = v[15];
    p.swing_com_dx_m = v[16];
    p.swing_com_dz_m = v[17];
    p.gravity_m_s2 = v[18];
    p.n_steps = (int)v[19];
    if (split) {
        gait_params_t q = p;
        q.base_z_start_m = q.base_x_start_m = q.foot_x_start_m = 1.0e30f;
        flags = gait_plan_prepare((gait_plan_t *)plan, &q);
        flags |= gait_plan_place((gait_plan_t *)plan, p.base_x_start_m, p.base_z_start_m, p.foot_x_start_m);
    } else {
        flags = gait_plan((gait_plan_t *)plan, &p);
    }
    if (clamped) {
        params_to_array(&((gait_plan_t *)plan)->p, clamped);
    }
    return flags;
}

static float *put_state(float *o, const gait_state_t *s)
{
    const float a[NSTATE] = { s->x_m, s->z_m, s->pitch_rad, s->xd_m_s, s->zd_m_s, s->pitchd_rad_s,
                              s->xdd_m_s2, s->zdd_m_s2, s->pitchdd_rad_s2 };
    memcpy(o, a, sizeof(a));
    return o + NSTATE;
}

/* out[n * NEVAL]: one row per time. */
void gait_shim_eval(const void *plan, const float *t, int n, float *out)
{
    for (int i = 0; i < n; ++i) {
        gait_ref_t r;
        float *o = out + (size_t)i * NEVAL;
        gait_eval((const gait_plan_t *)plan, t[i], &r);
        *o++ = (float)r.phase;
        *o++ = (float)r.segment;
        *o++ = (float)r.support;
        *o++ = (float)r.swing_leg;
        *o++ = (float)r.step;
        *o++ = (float)r.steps_done;
        *o++ = (float)r.done;
        *o++ = r.phase_time_s;
        *o++ = r.phase_duration_s;
        o = put_state(o, &r.base);
        o = put_state(o, &r.foot[LEG_LEFT]);
        o = put_state(o, &r.foot[LEG_RIGHT]);
        *o++ = r.foothold_x_m[LEG_LEFT];
        *o++ = r.foothold_x_m[LEG_RIGHT];
        *o++ = r.liftoff_x_m;
        *o++ = r.foothold_z_m;
        *o++ = r.support_x_m;
        *o++ = r.swing_com_x_m;
        *o++ = r.swing_com_z_m;
        *o++ = r.swing_com_xd_m_s;
        *o++ = r.swing_com_zd_m_s;
        *o++ = r.swing_com_xdd_m_s2;
        *o++ = r.swing_com_zdd_m_s2;
        *o++ = r.u_m_s2;
    }
}

/* The plan's derived numbers, then (x - p, v, a) at the start and the end
 * of the first, middle and last kind of single support. */
void gait_shim_info(const void *plan_v, float *out)
{
    const gait_plan_t *pl = (const gait_plan_t *)plan_v;
    const float a[10] = { pl->omega_rad_s, pl->k_u, pl->foothold_z_m, pl->swing_height_m, pl->period_s,
                          pl->t_final_start_s, pl->t_end_s, pl->x_rest_m, (float)GAIT_NCOEF, (float)GAIT_MAX_STEPS };
    memcpy(out, a, sizeof(a));
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            out[10 + 6 * i + j] = pl->ss[i].start[j];
            out[10 + 6 * i + 3 + j] = pl->ss[i].end[j];
        }
    }
}

float gait_shim_ss_start(const void *plan, int k) { return gait_ss_start_s((const gait_plan_t *)plan, k); }

float gait_shim_foothold(const void *plan, int k) { return gait_foothold_x((const gait_plan_t *)plan, k); }

/* The touchdown detector over a force sequence: params (on_n, off_n,
 * on_cycles, off_cycles), initial state, then per sample the state after
 * it and the edge it caused. */
void gait_shim_contact_run(const float *params, int in_contact, const float *fz, int n, int *state, int *event)
{
    gait_contact_params_t p;
    gait_contact_t c;
    if (params) {
        p.on_n = params[0];
        p.off_n = params[1];
        p.on_cycles = (int)params[2];
        p.off_cycles = (int)params[3];
    } else {
        gait_contact_default(&p);
    }
    (void)gait_contact_params_clamp(&p);   /* as the node holds its tables */
    gait_contact_reset(&c, in_contact);
    for (int i = 0; i < n; ++i) {
        event[i] = gait_contact_update(&p, &c, fz[i]);
        state[i] = c.in_contact;
    }
}

void gait_shim_contact_defaults(float *out)
{
    gait_contact_params_t p;
    gait_contact_default(&p);
    out[0] = p.on_n;
    out[1] = p.off_n;
    out[2] = (float)p.on_cycles;
    out[3] = (float)p.off_cycles;
}
