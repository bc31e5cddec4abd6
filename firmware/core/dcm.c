#include "dcm.h"

#include "core_util.h"

void dcm_params_default(dcm_params_t *p)
{
    DCM_PARAM_TABLE(CU_DEFAULT_R, CU_DEFAULT_I)
}

#define CU_PARAMS_T dcm_params_t
static const cu_real_range_t real_ranges[] = {DCM_PARAM_TABLE(CU_RANGE_R, CU_NO_ROW)};
#undef CU_PARAMS_T

unsigned dcm_params_clamp(dcm_params_t *p)
{
    return cu_clamp_ranges(p, real_ranges, CU_COUNT(real_ranges), NULL, 0, 1u);
}

void dcm_reset(dcm_state_t *s)
{
    s->cop_m = R(0.0f);
    s->valid = 0;
}

void dcm_step(const dcm_params_t *p, dcm_state_t *s, const dcm_input_t *in, dcm_out_t *out)
{
    const real_t w = p->omega_rad_s;
    const real_t k = p->gain;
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
        const real_t step = p->cop_rate_max_m_s * p->dt_s;
        cop = real_clamp(real_clamp(cop, s->cop_m - step, s->cop_m + step), lo, hi);
    }
    s->cop_m = cop;
    s->valid = 1;
    out->cop_cmd_m = cop;
    out->saturated = cop != want;
    out->xdd_cmd_m_s2 = w * w * (x - out->cop_cmd_m) + u;
}
