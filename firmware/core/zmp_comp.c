#include "zmp_comp.h"

void zc_params_default(zc_params_t *p)
{
    p->enabled = 1;
    p->form = ZC_FORM_FORCE;
    p->k_gain = R(3.0f);
    p->band_m = R(0.07f);
    /* The heel side is watched, not acted on. Measured with the sweep
     * (docs/firmware.md): behind the heel the base of a pulled robot
     * lingers on the same side of the ZMP for the whole single support,
     * so the offset's acceleration and its braking at the range's end
     * pay about the same, and the braking came last: acting on both
     * sides cost 1-2 N of pull at 4 of 8 onsets and bought 1 N at 2. */
    p->act_on_heel = 0;
    p->m0_kg = R(13.0f);
    p->ms_kg = R(3.0f);
    p->m_total_kg = R(16.0f);
    p->gravity_m_s2 = R(9.81f);
    /* 1 cm: the ZMP band's boundary is 3.5 cm from the ankle, the base is
     * rarely within 1 cm of it while the ZMP is outside. */
    p->den_min_m = R(0.01f);
    /* 0.6 g: the feet keep 40 % of the weight at the most negative command. */
    p->zdd_max_m_s2 = R(6.0f);
    p->fz_min_n = R(40.0f);
    /* The base may rise 3 cm (the knee stays bent: hip-ankle 0.57 of 0.6 m
     * reach at z0 + 3 cm) and sink 6 cm. */
    p->dz_min_m = R(-0.06f);
    p->dz_max_m = R(0.03f);
    p->return_s = R(0.3f);
    p->dt_s = R(0.001f);
}

void zc_reset(zc_state_t *s)
{
    s->mode = ZC_IDLE;
    s->dz_m = s->dzd_m_s = R(0.0f);
    s->ret_t_s = s->ret_c2 = s->ret_c3 = s->ret_dz0 = s->ret_v0 = R(0.0f);
}

/* x with its magnitude floored at lo, keeping its sign (+lo for 0 and NaN). */
static real_t floor_abs(real_t x, real_t lo, unsigned *flags)
{
    if (x >= lo || x <= -lo) {
        return x;
    }
    *flags |= ZC_FLAG_SINGULAR;
    return x < R(0.0f) ? -lo : lo;
}

real_t zc_e_acc(const zc_params_t *p, const zc_input_t *in, real_t boundary_rel_m, unsigned *flags)
{
    const real_t den_min = p->den_min_m > R(1e-4f) ? p->den_min_m : R(1e-4f);
    const real_t m0 = p->m0_kg > R(0.1f) ? p->m0_kg : R(0.1f);
    const real_t xb = boundary_rel_m, xz = in->zmp_rel_m, x0 = in->base_rel_m;
    const real_t d_b = floor_abs(xb - x0, den_min, flags);
    if (p->form == ZC_FORM_FORCE) {
        const real_t fz = real_clamp(real_sanitize(in->fz_total_n), R(0.0f), R(1e4f));
        return fz * (xz - xb) / (m0 * d_b);
    }
    const real_t d_z = floor_abs(xz - x0, den_min, flags);
    real_t num = m0 * in->base_xdd_m_s2 * in->base_z_m;
    if (in->single_support) {
        num += p->ms_kg * ((in->swing_zdd_m_s2 + p->gravity_m_s2) * (x0 - in->swing_rel_m) +
                           in->swing_xdd_m_s2 * in->swing_z_m);
    }
    return (xb - xz) * num / (m0 * d_b * d_z);
}

static void start_return(const zc_params_t *p, zc_state_t *s)
{
    const real_t T = p->return_s > R(0.01f) ? p->return_s : R(0.01f);
    s->mode = ZC_RETURN;
    s->ret_t_s = R(0.0f);
    s->ret_dz0 = s->dz_m;
    s->ret_v0 = s->dzd_m_s;
    /* dz(T) = 0, dz'(T) = 0 */
    s->ret_c2 = (R(-3.0f) * s->dz_m - R(2.0f) * s->dzd_m_s * T) / (T * T);
    s->ret_c3 = (R(2.0f) * s->dz_m + s->dzd_m_s * T) / (T * T * T);
}

/* The acceleration limits that keep dz in range: moving towards a bound,
 * the velocity may not exceed what zdd_max can stop before it. */
static real_t limit_reach(const zc_params_t *p, const zc_state_t *s, real_t a, unsigned *flags)
{
    const real_t dt = p->dt_s > R(1e-5f) ? p->dt_s : R(1e-5f);
    const real_t amax = p->zdd_max_m_s2;
    const real_t up = p->dz_max_m - s->dz_m, down = s->dz_m - p->dz_min_m;
    const real_t v_up = real_sqrt(R(2.0f) * amax * (up > R(0.0f) ? up : R(0.0f)));
    const real_t v_down = real_sqrt(R(2.0f) * amax * (down > R(0.0f) ? down : R(0.0f)));
    const real_t a_hi = (v_up - s->dzd_m_s) / dt, a_lo = (-v_down - s->dzd_m_s) / dt;
    const real_t limited = real_clamp(a, a_lo, a_hi > a_lo ? a_hi : a_lo);
    if (limited != a) {
        *flags |= ZC_FLAG_REACH;
    }
    return limited;
}

void zc_step(const zc_params_t *p, zc_state_t *s, const zc_input_t *in, zc_out_t *out)
{
    const real_t dt = p->dt_s > R(1e-5f) ? p->dt_s : R(1e-5f);
    const real_t half = R(0.5f) * real_clamp(p->band_m, R(0.0f), R(0.5f));
    const real_t zmp = real_sanitize(in->zmp_rel_m);
    const int outside = in->zmp_valid && (zmp > half || (p->act_on_heel && zmp < -half));
    unsigned flags = 0;
    real_t a = R(0.0f), e = R(0.0f);

    if (p->enabled && outside) {
        s->mode = ZC_ACTIVE;
    } else if (s->mode == ZC_ACTIVE) {
        start_return(p, s);
    }

    if (s->mode == ZC_ACTIVE) {
        e = zc_e_acc(p, in, zmp > R(0.0f) ? half : -half, &flags);
        a = real_sanitize(p->k_gain * e);
        if (a > p->zdd_max_m_s2 || a < -p->zdd_max_m_s2) {
            a = real_clamp(a, -p->zdd_max_m_s2, p->zdd_max_m_s2);
            flags |= ZC_FLAG_SATURATED;
        }
        a = limit_reach(p, s, a, &flags);
        /* Never unload the feet, F_z + m dz'' >= fz_min: this one is
         * physics, so it comes after the reach limit (the range is then
         * held hard below). */
        const real_t fz = real_clamp(real_sanitize(in->fz_total_n), R(0.0f), R(1e4f));
        const real_t m = p->m_total_kg > R(0.1f) ? p->m_total_kg : R(0.1f);
        const real_t a_unload = (p->fz_min_n - fz) / m;
        if (a < a_unload) {
            a = a_unload;
            flags |= ZC_FLAG_UNLOAD;
        }
        a = real_clamp(a, -p->zdd_max_m_s2, p->zdd_max_m_s2);
        s->dzd_m_s += a * dt;
        s->dz_m += s->dzd_m_s * dt;
        if (s->dz_m > p->dz_max_m || s->dz_m < p->dz_min_m) {
            s->dz_m = real_clamp(s->dz_m, p->dz_min_m, p->dz_max_m);
            s->dzd_m_s = R(0.0f);
            flags |= ZC_FLAG_REACH;
        }
    } else if (s->mode == ZC_RETURN) {
        s->ret_t_s += dt;
        const real_t t = s->ret_t_s;
        if (t >= p->return_s) {
            zc_reset(s);
        } else {
            s->dz_m = s->ret_dz0 + t * (s->ret_v0 + t * (s->ret_c2 + t * s->ret_c3));
            s->dzd_m_s = s->ret_v0 + t * (R(2.0f) * s->ret_c2 + R(3.0f) * s->ret_c3 * t);
            a = R(2.0f) * s->ret_c2 + R(6.0f) * s->ret_c3 * t;
        }
    }
    out->dz_m = s->dz_m;
    out->dzd_m_s = s->dzd_m_s;
    out->dzdd_m_s2 = a;
    out->e_acc_m_s2 = e;
    out->mode = s->mode;
    out->flags = flags;
}
