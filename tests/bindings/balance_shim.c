/* Flat ctypes API of the balance modules beyond the paper (firmware/core
 * dcm.h, step_adjust.h, step_timing.h) for balance.py beside it: arrays of
 * float in and out, so the tests need no struct layouts. */
#include <stddef.h>

#include "capture.h"
#include "dcm.h"
#include "gait.h"
#include "shim_abi.h"
#include "step_adjust.h"
#include "step_timing.h"

#define SA_NPARAM 29
#define ST_NPARAM 4
#define ST_NIN 12
#define ST_NOUT 4
#define SA_NREF 24
#define SA_NSTATE 17

static const shim_abi_t k_abi[] = {
    { "dcm_in", 8 }, { "dcm_out", 6 }, { "dcm_params", 3 }, { "sa_params", SA_NPARAM }, { "sa_ref", SA_NREF },
    { "sa_state", SA_NSTATE }, { "sa_base", 4 }, { "swing_shape", 6 }, { "st_params", ST_NPARAM },
    { "st_in", ST_NIN }, { "st_out", ST_NOUT }, { "cap_in", 4 }, { "cap_regions", CAP_STEPS_MAX + 1 },
};
SHIM_ABI(balance_shim, k_abi)

/* in: x, xd, x_ref, xd_ref, xdd_ref, u, cop_lo, cop_hi
 * out: xi, xi_ref, cop_ref, cop_cmd, xdd_cmd, saturated */
size_t dcm_shim_state_size(void) { return sizeof(dcm_state_t); }
void dcm_shim_reset(void *state) { dcm_reset((dcm_state_t *)state); }

/* state: NULL for a memoryless call (no rate limit) */
void dcm_shim_step(float omega, float gain, float cop_rate, void *state, const float in[8], float out[6])
{
    dcm_params_t p = { omega, gain, cop_rate, 0.001f };
    (void)dcm_params_clamp(&p);   /* as the node holds its tables (fw_config_hold_modules) */
    dcm_state_t fresh;
    dcm_reset(&fresh);
    const dcm_input_t d = { in[0], in[1], in[2], in[3], in[4], in[5], in[6], in[7] };
    dcm_out_t o;
    dcm_step(&p, state ? (dcm_state_t *)state : &fresh, &d, &o);
    out[0] = o.xi_m;
    out[1] = o.xi_ref_m;
    out[2] = o.cop_ref_m;
    out[3] = o.cop_cmd_m;
    out[4] = o.xdd_cmd_m_s2;
    out[5] = (float)o.saturated;
}

void dcm_shim_defaults(float out[3])
{
    dcm_params_t p;
    dcm_params_default(&p);
    out[0] = p.omega_rad_s;
    out[1] = p.gain;
    out[2] = p.cop_rate_max_m_s;
}

size_t sa_shim_state_size(void) { return sizeof(sa_state_t); }
size_t sa_shim_plan_size(void) { return sizeof(gait_plan_t); }
void sa_shim_reset(void *state) { sa_reset((sa_state_t *)state); }

/* The gait module's default walk, planned. */
void sa_shim_plan_default(void *plan)
{
    gait_params_t gp;
    gait_params_default(&gp);
    (void)gait_plan((gait_plan_t *)plan, &gp);
}

/* The table's order (balance.py's SA_PARAMS), then the timing's cost:
 * st.candidates, st.w_time, st.w_step, st.w_offset. */
void sa_shim_defaults(float out[SA_NPARAM])
{
    sa_params_t p;
    sa_params_default(&p);
    const float v[SA_NPARAM] = { (float)p.enabled, p.omega_rad_s, p.sole_ahead_m, p.sole_behind_m,
                                 p.step_gain_ahead, p.step_gain_behind, p.deadband_m, p.step_min_m, p.step_max_m,
                                 p.long_step_m, (float)p.n_step, p.swing_speed_max_m_s,
                                 p.follow_rad_s, p.rate_max_m_s, p.acc_max_m_s2, p.freeze_s, p.filter_s,
                                 p.touchdown_lead_s, (float)p.timing, p.time_rate_max, p.time_rate_min,
                                 p.time_rate_slew_per_s, p.swing_height_m, p.swing_com_ratio, p.dt_s,
                                 (float)p.st.candidates, p.st.w_time, p.st.w_step, p.st.w_offset };
    for (int i = 0; i < SA_NPARAM; ++i) {
        out[i] = v[i];
    }
}

/* segment, step, swing_leg, phase_time, phase_duration, base x, base xd,
 * foot l x, xd, xdd, foot r x, xd, xdd, foothold l, foothold r, liftoff,
 * support_x, swing_com_x, base xdd, foot l z, zd, foot r z, zd, foothold z */
static void ref_out(const gait_ref_t *r, float out[SA_NREF])
{
    const float v[SA_NREF] = { (float)r->segment, (float)r->step, (float)r->swing_leg, r->phase_time_s,
                               r->phase_duration_s, r->base.x_m, r->base.xd_m_s, r->foot[0].x_m,
                               r->foot[0].xd_m_s, r->foot[0].xdd_m_s2, r->foot[1].x_m, r->foot[1].xd_m_s,
                               r->foot[1].xdd_m_s2, r->foothold_x_m[0], r->foothold_x_m[1], r->liftoff_x_m,
                               r->support_x_m, r->swing_com_x_m, r->base.xdd_m_s2, r->foot[0].z_m,
                               r->foot[0].zd_m_s, r->foot[1].z_m, r->foot[1].zd_m_s, r->foothold_z_m };
    for (int i = 0; i < SA_NREF; ++i) {
        out[i] = v[i];
    }
}

/* st: off l, off r, base_off, delta, delta_rate, xi_err, xi_err_land, step, swing_leg, limited, target,
 * phase, time_rate, remaining, warped, steps_needed, time_skip */
/* base: x, xd, the left and right touchdown detectors (0/1) */
void sa_shim_step(const float prm[SA_NPARAM], void *state, const void *plan, float t_s, const float base[4],
                  float nominal[SA_NREF], float adjusted[SA_NREF], float st[SA_NSTATE])
{
    sa_params_t p = { (int)prm[0], prm[1], prm[2], prm[3], prm[4], prm[5], prm[6], prm[7],
                            prm[8], prm[9], (int)prm[10], prm[11], prm[12], prm[13], prm[14], prm[15],
                            prm[16], prm[17], (int)prm[18], prm[19], prm[20], prm[21], prm[22], prm[23],
                            prm[24], { (int)prm[25], prm[26], prm[27], prm[28] } };
    (void)sa_params_clamp(&p);
    sa_state_t *s = (sa_state_t *)state;
    gait_ref_t ref;
    gait_eval((const gait_plan_t *)plan, t_s, &ref);
    ref_out(&ref, nominal);
    const sa_input_t in = { base[0], base[1], { base[2] != 0.0f, base[3] != 0.0f } };
    sa_step(&p, s, &in, &ref);
    ref_out(&ref, adjusted);
    const float v[SA_NSTATE] = { s->off_m[0], s->off_m[1], s->base_off_m, s->delta_m, s->delta_rate_m_s,
                          s->xi_err_m, s->xi_err_land_m, (float)s->step, (float)s->swing_leg,
                          (float)s->limited, s->target_m, s->phase, s->time_rate, s->remaining_s,
                          (float)s->warped, (float)s->steps_needed, s->time_skip_s };
    for (int i = 0; i < SA_NSTATE; ++i) {
        st[i] = v[i];
    }
}

/* out: q, dq, ddq, beta, dbeta, ddbeta at c */
void sa_shim_swing_shape(float c, float out[6])
{
    gait_swing_shape_t g;
    gait_swing_shape(c, &g);
    out[0] = g.q;
    out[1] = g.dq;
    out[2] = g.ddq;
    out[3] = g.beta;
    out[4] = g.dbeta;
    out[5] = g.ddbeta;
}

void st_shim_defaults(float out[ST_NPARAM])
{
    st_params_t p;
    st_params_default(&p);
    out[0] = (float)p.candidates;
    out[1] = p.w_time;
    out[2] = p.w_step;
    out[3] = p.w_offset;
}

/* prm: candidates, w_time, w_step, w_offset
 * in: err, sole, omega, gain, deadband, planned, soonest, latest, foot, move, offset_lo, offset_hi
 * out: land, offset, uncaptured, cost */
void st_shim_plan(const float prm[ST_NPARAM], const float in[ST_NIN], float out[ST_NOUT])
{
    st_params_t p = { (int)prm[0], prm[1], prm[2], prm[3] };
    (void)st_params_clamp(&p);
    const st_input_t i = { in[0], in[1], in[2], in[3], in[4], in[5], in[6], in[7], in[8], in[9], in[10], in[11] };
    st_out_t o;
    st_plan(&p, &i, &o);
    out[0] = o.land_s;
    out[1] = o.offset_m;
    out[2] = o.uncaptured_m;
    out[3] = o.cost;
}

float st_shim_predicted_error(float err, float sole, float omega, float t)
{
    return st_predicted_error(err, sole, omega, t);
}

/* in: omega, sole, step, step_time; out: d_0 .. d_CAP_STEPS_MAX */
void cap_shim_regions(const float in[4], float out[CAP_STEPS_MAX + 1])
{
    const cap_input_t c = { in[0], in[1], in[2], in[3] };
    cap_regions(&c, out);
}

int cap_shim_steps_needed(const float in[4], float offset)
{
    const cap_input_t c = { in[0], in[1], in[2], in[3] };
    return cap_steps_needed(&c, offset);
}
