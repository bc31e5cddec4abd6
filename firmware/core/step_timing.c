#include "step_timing.h"

#include <stddef.h>

#include "core_util.h"

void st_params_default(st_params_t *p)
{
    ST_PARAM_TABLE(CU_DEFAULT_R, CU_DEFAULT_I)
}

#define CU_PARAMS_T st_params_t
static const cu_real_range_t real_ranges[] = {ST_PARAM_TABLE(CU_RANGE_R, CU_NO_ROW)};
static const cu_int_range_t int_ranges[] = {ST_PARAM_TABLE(CU_NO_ROW, CU_RANGE_I)};
#undef CU_PARAMS_T

unsigned st_params_clamp(st_params_t *p)
{
    return cu_clamp_ranges(p, real_ranges, CU_COUNT(real_ranges), int_ranges, CU_COUNT(int_ranges), 1u);
}

/* e(T) from the growth g = exp(w T) (header). */
static real_t grown_error(real_t e, real_t c, real_t g)
{
    const real_t mag = real_abs(e);
    if (mag <= c) {
        return e;
    }
    const real_t grown = c + (mag - c) * g;
    return e > R(0.0f) ? grown : -grown;
}

real_t st_predicted_error(real_t err_m, real_t sole_m, real_t omega_rad_s, real_t t_s)
{
    return grown_error(real_sanitize(err_m), real_abs(real_sanitize(sole_m)),
                       cu_exp_pos(real_sanitize(omega_rad_s) * real_clamp(real_sanitize(t_s), R(0.0f), R(10.0f))));
}

/* One candidate landing T: the offset that minimises the cost within what
 * the swing reaches by then (closed form: the unconstrained minimiser of
 * w_offset (want - d)^2 + w_step d^2, clamped), and its cost. */
static real_t candidate_cost(const st_params_t *p, const st_input_t *in, real_t t, real_t growth, real_t *offset,
                             real_t *uncaptured)
{
    const real_t e = grown_error(in->err_m, in->sole_m, growth);
    const real_t db = in->deadband_m;
    const real_t want = e * real_clamp((real_abs(e) - db) / db, R(0.0f), R(1.0f)) * in->gain;
    const real_t lo = real_clamp(in->foot_m - in->move_m_s * t, in->offset_lo_m, in->offset_hi_m);
    const real_t hi = real_clamp(in->foot_m + in->move_m_s * t, in->offset_lo_m, in->offset_hi_m);
    const real_t d = real_clamp(p->w_offset * want / (p->w_offset + p->w_step), lo, hi);
    const real_t r = want - d, dt = t - in->planned_s;
    *offset = d;
    *uncaptured = r;
    return p->w_offset * r * r + p->w_step * d * d + p->w_time * dt * dt;
}

/* The input held to what the plan can use (NaN read as 0): times within
 * [0, 10] s, a positive deadband; then the latest not before the soonest
 * and the reach in order. */
#define ST_IN_ROW(field, lo, hi) {(unsigned short)offsetof(st_input_t, field), R(lo), R(hi)}
static const cu_real_range_t k_input_ranges[] = {
    ST_IN_ROW(err_m, -10.0f, 10.0f),     ST_IN_ROW(sole_m, 0.0f, 1.0f),       ST_IN_ROW(omega_rad_s, 0.0f, 20.0f),
    ST_IN_ROW(gain, 0.0f, 10.0f),        ST_IN_ROW(deadband_m, 1e-4f, 1.0f),  ST_IN_ROW(planned_s, 0.0f, 10.0f),
    ST_IN_ROW(soonest_s, 0.0f, 10.0f),   ST_IN_ROW(latest_s, 0.0f, 10.0f),    ST_IN_ROW(foot_m, -10.0f, 10.0f),
    ST_IN_ROW(move_m_s, 0.0f, 100.0f),   ST_IN_ROW(offset_lo_m, -10.0f, 10.0f), ST_IN_ROW(offset_hi_m, -10.0f, 10.0f),
};

static st_input_t sanitized(const st_input_t *in)
{
    st_input_t c = *in;
    (void)cu_clamp_ranges(&c, k_input_ranges, CU_COUNT(k_input_ranges), NULL, 0, 1u);
    c.latest_s = c.latest_s < c.soonest_s ? c.soonest_s : c.latest_s;
    c.offset_hi_m = c.offset_hi_m < c.offset_lo_m ? c.offset_lo_m : c.offset_hi_m;
    return c;
}

void st_plan(const st_params_t *p, const st_input_t *in, st_out_t *out)
{
    const st_input_t s = sanitized(in);
    const int n = p->candidates;
    const real_t h = (s.latest_s - s.soonest_s) / (real_t)(n - 1);
    /* The plan's own landing first, so that it stands on a tie; then
     * exp(w T) along the grid: its first value, then one factor a step,
     * held at cu_exp_pos's ceiling. */
    out->land_s = s.planned_s;
    out->cost = candidate_cost(p, &s, s.planned_s, cu_exp_pos(s.omega_rad_s * s.planned_s), &out->offset_m,
                               &out->uncaptured_m);
    real_t growth = cu_exp_pos(s.omega_rad_s * s.soonest_s);
    const real_t factor = cu_exp_pos(s.omega_rad_s * h);
    for (int k = 0; k < n; ++k) {
        const real_t t = s.soonest_s + h * (real_t)k;
        real_t d, r;
        const real_t j = candidate_cost(p, &s, t, growth, &d, &r);
        if (j < out->cost) {
            out->cost = j;
            out->land_s = t;
            out->offset_m = d;
            out->uncaptured_m = r;
        }
        growth = growth * factor > CU_EXP_MAX ? CU_EXP_MAX : growth * factor;
    }
}
