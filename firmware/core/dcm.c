#include "dcm.h"

#include "core_util.h"

void dcm_params_default(dcm_params_t *p)
{
    /* z0 = 0.58 m; the node sets it from its gait plan at each walk's start. */
    p->omega_rad_s = R(4.11f);
    /* The DCM error decays at (k - 1) w. With fixed footholds a hard push
     * is survived only with the CoP on the sole's edge from its first tens
     * of milliseconds: a high gain puts it there (docs/balance.md). */
    p->gain = R(5.0f);
    /* 5 m/s: a 24 cm step crossed in about 50 ms, inside the double
     * support's 0.1 s; 2 m/s held the CoP back from the front foot that
     * brakes a hard push. */
    p->cop_rate_max_m_s = R(5.0f);
    p->dt_s = R(CU_PERIOD_S);
}

void dcm_reset(dcm_state_t *s)
{
    s->cop_m = R(0.0f);
    s->valid = 0;
}

void dcm_step(const dcm_params_t *p, dcm_state_t *s, const dcm_input_t *in, dcm_out_t *out)
{
    const real_t w = real_clamp(real_sanitize(p->omega_rad_s), R(1.0f), R(10.0f));
    const real_t k = real_clamp(real_sanitize(p->gain), R(1.0f), R(10.0f));
    const real_t x = real_sanitize(in->x_m), xr = real_sanitize(in->x_ref_m);
    const real_t u = real_sanitize(in->u_m_s2);
    const real_t inv_w = R(1.0f) / w;
    out->xi_m = x + real_sanitize(in->xd_m_s) * inv_w;
    out->xi_ref_m = xr + real_sanitize(in->xd_ref_m_s) * inv_w;
    out->cop_ref_m = xr - (real_sanitize(in->xdd_ref_m_s2) - u) * inv_w * inv_w;
    const real_t want = out->cop_ref_m + k * (out->xi_m - out->xi_ref_m);
    const real_t lo = real_sanitize(in->cop_lo_m);
    const real_t hi = real_sanitize(in->cop_hi_m) < lo ? lo : real_sanitize(in->cop_hi_m);
    real_t cop = real_clamp(want, lo, hi);
    if (s->valid) {
        const real_t step = real_clamp(p->cop_rate_max_m_s, R(0.1f), R(100.0f)) *
                            real_clamp(p->dt_s, R(1e-4f), R(0.1f));
        cop = real_clamp(real_clamp(cop, s->cop_m - step, s->cop_m + step), lo, hi);
    }
    s->cop_m = cop;
    s->valid = 1;
    out->cop_cmd_m = cop;
    out->saturated = cop != want;
    out->xdd_cmd_m_s2 = w * w * (x - out->cop_cmd_m) + u;
}
