#include "zmp_comp.h"

#include "core_util.h"

void zc_params_default(zc_params_t *p, const robot_model_t *m)
{
#define ZC_DEFAULT_R(field, def, unit, lo, hi, why) p->field = QR(def);
#define ZC_DEFAULT_T(field, def, unit, lo, hi, why) p->field = QR_DT(def);
    ZC_PARAM_TABLE(ZC_DEFAULT_R, ZC_DEFAULT_R, ZC_DEFAULT_T, CU_DEFAULT_I, CU_NO_DERIVED, CU_NO_DERIVED)
#undef ZC_DEFAULT_R
#undef ZC_DEFAULT_T
    const real_t leg_kg = m->thigh_mass_kg + m->shank_mass_kg + m->foot_mass_kg;
    p->m0_kg = qr_from_real(m->base_mass_kg + leg_kg);
    p->ms_kg = qr_from_real(leg_kg);
    p->m_total_kg = qr_from_real(m->base_mass_kg + R(2.0f) * leg_kg);
    p->gravity_m_s2 = qr_from_real(m->gravity_m_s2);
}

/* A qr_t or qr_dt_t row of the table (R, F, T), its bounds in the build's
 * own format (QR, QR_DT constants). floored: 1 for F and T rows. */
typedef struct {
    unsigned short offset;
    unsigned char floored;
    qr_t lo, hi;
} zc_range_t;

/* The bounds fold to constants in either format. A T row's field is a
 * qr_dt_t, in both builds the type qr_t is, so one loop holds it. */
#define ZC_RANGE_R(field, def, unit, lo, hi, why) {offsetof(zc_params_t, field), 0, QR(lo), QR(hi)},
#define ZC_RANGE_F(field, def, unit, lo, hi, why) {offsetof(zc_params_t, field), 1, QR(lo), QR(hi)},
#define ZC_RANGE_T(field, def, unit, lo, hi, why) {offsetof(zc_params_t, field), 1, QR_DT(lo), QR_DT(hi)},
#define ZC_RANGE_DR(field, unit, lo, hi, why) {offsetof(zc_params_t, field), 0, QR(lo), QR(hi)},
#define ZC_RANGE_DF(field, unit, lo, hi, why) {offsetof(zc_params_t, field), 1, QR(lo), QR(hi)},
static const zc_range_t qr_ranges[] = {
    ZC_PARAM_TABLE(ZC_RANGE_R, ZC_RANGE_F, ZC_RANGE_T, CU_NO_ROW, ZC_RANGE_DR, ZC_RANGE_DF)};
#define CU_PARAMS_T zc_params_t
static const cu_int_range_t int_ranges[] = {
    ZC_PARAM_TABLE(CU_NO_ROW, CU_NO_ROW, CU_NO_ROW, CU_RANGE_I, CU_NO_DERIVED, CU_NO_DERIVED)};
#undef CU_PARAMS_T
#undef ZC_RANGE_R
#undef ZC_RANGE_F
#undef ZC_RANGE_T
#undef ZC_RANGE_DR
#undef ZC_RANGE_DF

_Static_assert(_Generic((qr_dt_t)0, qr_t: 1, default: 0), "a T row is held through a qr_t");

unsigned zc_params_clamp(zc_params_t *p)
{
    unsigned char *base = (unsigned char *)p;
    unsigned flags = 0u;
    for (int i = 0; i < CU_COUNT(qr_ranges); ++i) {
        const zc_range_t *r = &qr_ranges[i];
        qr_t *field = (qr_t *)(void *)(base + r->offset);
        const qr_t x = *field;
        const qr_t c = qr_clamp(r->floored && !(x > r->lo) ? r->lo : x, r->lo, r->hi);
        flags |= c != x ? 1u : 0u;
        *field = c;
    }
    return flags | cu_clamp_ranges(p, NULL, 0, int_ranges, CU_COUNT(int_ranges), 1u);
}

void zc_reset(zc_state_t *s)
{
    s->mode = ZC_IDLE;
    s->braking = 0;
    s->lift_m_s2 = QR(0.0f);
    s->dz_m = s->dzd_m_s = QR(0.0f);
    s->ret_t_s = QR_DT(0.0f);
    s->ret_c2 = s->ret_c3 = s->ret_dz0 = s->ret_v0 = QR(0.0f);
}

/* x with its magnitude floored at lo, keeping its sign (+lo for 0 and NaN). */
static qr_t floor_abs(qr_t x, qr_t lo, unsigned *flags)
{
    if (x >= lo || x <= qr_neg(lo)) {
        return x;
    }
    *flags |= ZC_FLAG_SINGULAR;
    return x < QR(0.0f) ? qr_neg(lo) : lo;
}

static qr_t feet_load(const zc_input_t *in)
{
    return qr_clamp(qr_sanitize(in->fz_total_n), QR(0.0f), QR(1e4f));
}

/* From here on p is as zc_params_clamp leaves it (the caller's part: zmp_comp.h). */
qr_t zc_e_acc(const zc_params_t *p, const zc_input_t *in, qr_t boundary_rel_m, unsigned *flags)
{
    const qr_t den_min = p->den_min_m;
    const qr_t m0 = p->m0_kg;
    const qr_t xb = boundary_rel_m, xz = in->zmp_rel_m, x0 = in->base_rel_m;
    const qr_t d_b = floor_abs(qr_sub(xb, x0), den_min, flags);
    if (p->form == ZC_FORM_FORCE) {
        return qr_div(qr_mul(feet_load(in), qr_sub(xz, xb)), qr_mul(m0, d_b));
    }
    const qr_t d_z = floor_abs(qr_sub(xz, x0), den_min, flags);
    qr_t num = qr_mul(qr_mul(m0, in->base_xdd_m_s2), in->base_z_m);
    if (in->single_support) {
        num = qr_add(num, qr_mul(p->ms_kg, qr_add(qr_mul(qr_add(in->swing_zdd_m_s2, p->gravity_m_s2),
                                                          qr_sub(x0, in->swing_rel_m)),
                                                  qr_mul(in->swing_xdd_m_s2, in->swing_z_m))));
    }
    return qr_div(qr_mul(qr_sub(xb, xz), num), qr_mul(qr_mul(m0, d_b), d_z));
}

static void start_cubic(const zc_params_t *p, zc_state_t *s)
{
    const qr_t T = p->return_s;
    const qr_t T2 = qr_mul(T, T);
    s->mode = ZC_RETURN;
    s->braking = 0;
    s->ret_t_s = QR_DT(0.0f);
    s->ret_dz0 = s->dz_m;
    s->ret_v0 = s->dzd_m_s;
    /* dz(T) = 0, dz'(T) = 0 */
    s->ret_c2 = qr_div(qr_sub(qr_mul(QR(-3.0f), s->dz_m), qr_mul(qr_mul(QR(2.0f), s->dzd_m_s), T)), T2);
    s->ret_c3 = qr_div(qr_add(qr_mul(QR(2.0f), s->dz_m), qr_mul(s->dzd_m_s, T)), qr_mul(T2, T));
}

/* A PLANNED lift still rising brakes at brake_m_s2 first, then returns. */
static void start_return(const zc_params_t *p, zc_state_t *s)
{
    if (p->lift == ZC_LIFT_PLANNED && s->dzd_m_s > QR(0.0f)) {
        s->mode = ZC_RETURN;
        s->braking = 1;
        return;
    }
    start_cubic(p, s);
}

/* The acceleration limits that keep dz in range: moving towards a bound,
 * the velocity may not exceed what zdd_max can stop before it. */
static qr_t limit_reach(const zc_params_t *p, const zc_state_t *s, qr_t a, unsigned *flags)
{
    const qr_dt_t dt = p->dt_s;
    const qr_t two_amax = qr_mul(QR(2.0f), p->zdd_max_m_s2);
    const qr_t up = qr_sub(p->dz_max_m, s->dz_m), down = qr_sub(s->dz_m, p->dz_min_m);
    const qr_t v_up = qr_sqrt(qr_mul(two_amax, up > QR(0.0f) ? up : QR(0.0f)));
    const qr_t v_down = qr_sqrt(qr_mul(two_amax, down > QR(0.0f) ? down : QR(0.0f)));
    const qr_t a_hi = qr_div_dt(qr_sub(v_up, s->dzd_m_s), dt);
    const qr_t a_lo = qr_div_dt(qr_sub(qr_neg(v_down), s->dzd_m_s), dt);
    const qr_t limited = qr_clamp(a, a_lo, a_hi > a_lo ? a_hi : a_lo);
    if (limited != a) {
        *flags |= ZC_FLAG_REACH;
    }
    return limited;
}

/* PLANNED while outside: up or nothing, and no more than a lift held for
 * hold_s T and then braked at brake_m_s2 b fits in the stroke left S:
 * a T^2/2 + v T + (v + a T)^2 / (2 b) <= S, scaled by 2 b / T^2 for Q16.16. */
static qr_t limit_planned(const zc_params_t *p, zc_state_t *s, qr_t a, unsigned *flags)
{
    if (a < s->lift_m_s2) {
        a = s->lift_m_s2;
    }
    s->lift_m_s2 = a;
    const qr_t T = p->hold_s, b = p->brake_m_s2, v = s->dzd_m_s;
    const qr_t up = qr_sub(p->dz_max_m, s->dz_m);
    const qr_t v_T = qr_div(v, T);
    const qr_t B = qr_add(b, qr_mul(QR(2.0f), v_T));
    const qr_t C = qr_sub(qr_add(qr_mul(qr_mul(QR(2.0f), b), v_T), qr_mul(v_T, v_T)),
                          qr_div(qr_mul(qr_mul(QR(2.0f), b), up), qr_mul(T, T)));
    const qr_t disc = qr_sub(qr_mul(B, B), qr_mul(QR(4.0f), C));
    const qr_t a_hi = disc > QR(0.0f) ? qr_mul(QR(0.5f), qr_sub(qr_sqrt(disc), B)) : QR(0.0f);
    const qr_t hi = a_hi > QR(0.0f) ? a_hi : QR(0.0f);
    if (a > hi) {
        *flags |= ZC_FLAG_REACH;
        return hi;
    }
    return a > QR(0.0f) ? a : QR(0.0f);
}

/* Never unload the feet, F_z + m dz'' >= fz_min: physics, so it comes
 * after the range's limits. */
static qr_t hold_loaded(const zc_params_t *p, const zc_input_t *in, qr_t a, unsigned *flags)
{
    const qr_t a_unload = qr_div(qr_sub(p->fz_min_n, feet_load(in)), p->m_total_kg);
    if (a < a_unload) {
        *flags |= ZC_FLAG_UNLOAD;
        return a_unload;
    }
    return a;
}

/* The offset integrated one period at a, held hard in its range. */
static void integrate(const zc_params_t *p, zc_state_t *s, qr_t a, qr_dt_t dt, unsigned *flags)
{
    s->dzd_m_s = qr_add(s->dzd_m_s, qr_mul_dt(a, dt));
    s->dz_m = qr_add(s->dz_m, qr_mul_dt(s->dzd_m_s, dt));
    if (s->dz_m > p->dz_max_m || s->dz_m < p->dz_min_m) {
        s->dz_m = qr_clamp(s->dz_m, p->dz_min_m, p->dz_max_m);
        s->dzd_m_s = QR(0.0f);
        *flags |= ZC_FLAG_REACH;
    }
}

/* ACTIVE: this cycle's offset acceleration, limited in the header's order,
 * and the offset integrated. */
static qr_t act(const zc_params_t *p, zc_state_t *s, const zc_input_t *in, qr_t e, qr_dt_t dt, unsigned *flags)
{
    const qr_t amax = p->zdd_max_m_s2;
    qr_t a = qr_sanitize(qr_mul(p->k_gain, e));
    if (a > amax || a < qr_neg(amax)) {
        a = qr_clamp(a, qr_neg(amax), amax);
        *flags |= ZC_FLAG_SATURATED;
    }
    a = p->lift == ZC_LIFT_PLANNED ? limit_planned(p, s, a, flags) : limit_reach(p, s, a, flags);
    a = qr_clamp(hold_loaded(p, in, a, flags), qr_neg(amax), amax);
    integrate(p, s, a, dt, flags);
    return a;
}

/* RETURN of a PLANNED lift, braking: brake_m_s2 until the rise stops
 * (the feet kept loaded), then the cubic from rest. */
static qr_t brake(const zc_params_t *p, zc_state_t *s, const zc_input_t *in, qr_dt_t dt, unsigned *flags)
{
    const qr_t a_stop = qr_neg(qr_div_dt(s->dzd_m_s, dt));
    qr_t a = qr_neg(p->brake_m_s2);
    a = hold_loaded(p, in, a < a_stop ? a_stop : a, flags);
    integrate(p, s, a, dt, flags);   /* still rising: only the top of the range can hold it */
    if (s->dzd_m_s <= QR(0.0f)) {
        s->dzd_m_s = QR(0.0f);
        start_cubic(p, s);
    }
    return a;
}

/* RETURN: the cubic at this cycle's time, or the end of it. */
static qr_t ret(const zc_params_t *p, zc_state_t *s, qr_dt_t dt)
{
    s->ret_t_s = qr_dt_add(s->ret_t_s, dt);
    const qr_t t = qr_from_dt(s->ret_t_s);
    if (t >= p->return_s) {
        zc_reset(s);
        return QR(0.0f);
    }
    s->dz_m = qr_add(s->ret_dz0, qr_mul(t, qr_add(s->ret_v0, qr_mul(t, qr_add(s->ret_c2, qr_mul(t, s->ret_c3))))));
    s->dzd_m_s = qr_add(s->ret_v0, qr_mul(t, qr_add(qr_mul(QR(2.0f), s->ret_c2),
                                                    qr_mul(qr_mul(QR(3.0f), s->ret_c3), t))));
    return qr_add(qr_mul(QR(2.0f), s->ret_c2), qr_mul(qr_mul(QR(6.0f), s->ret_c3), t));
}

void zc_step(const zc_params_t *p, zc_state_t *s, const zc_input_t *in, zc_out_t *out)
{
    const qr_dt_t dt = p->dt_s;
    const qr_t front = p->boundary_m, rear = qr_sub(p->boundary_m, p->band_m);
    const qr_t zmp = qr_sanitize(in->zmp_rel_m);
    const int outside = in->zmp_valid && (zmp > front || (p->act_on_heel && zmp < rear));
    unsigned flags = 0;
    qr_t a = QR(0.0f), e = QR(0.0f);

    if (p->enabled && outside) {
        s->lift_m_s2 = s->mode == ZC_ACTIVE ? s->lift_m_s2 : QR(0.0f);
        s->mode = ZC_ACTIVE;
        s->braking = 0;
    } else if (s->mode == ZC_ACTIVE) {
        start_return(p, s);
    }

    if (s->mode == ZC_ACTIVE) {
        e = zc_e_acc(p, in, zmp > front ? front : rear, &flags);
        a = act(p, s, in, e, dt, &flags);
    } else if (s->mode == ZC_RETURN) {
        a = s->braking ? brake(p, s, in, dt, &flags) : ret(p, s, dt);
    }
    out->dz_m = s->dz_m;
    out->dzd_m_s = s->dzd_m_s;
    out->dzdd_m_s2 = a;
    out->e_acc_m_s2 = e;
    out->mode = s->mode;
    out->flags = flags;
}

int zc_may_act(const zc_gate_t *g)
{
    const int dcm_holds = g->balance_dcm && !g->dcm_beyond;
    return g->planned_single && !g->swing_down && !g->stepping && !dcm_holds;
}

int zc_lift_fits(const zc_params_t *p, qr_t ss_left_s)
{
    /* left^2 zdd_max >= 4 dz_max: the time without a root or a division */
    return ss_left_s > QR(0.0f) &&
           qr_mul(qr_mul(ss_left_s, ss_left_s), p->zdd_max_m_s2) >= qr_mul(QR(4.0f), p->dz_max_m);
}
