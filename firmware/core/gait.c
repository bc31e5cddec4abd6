/* Gait planner (gait.h): the schedule, the GCIPM base path as a power
 * series per kind of step, quintic Hermite double supports, polynomial
 * swing paths, and the touchdown detector.
 *
 * Why a power series and not the textbook y = A sinh + B cosh + particular
 * polynomial: U(c) has degree 9, and the polynomial particular solution of
 * y_cc = kappa^2 y + U is -sum_j kappa^-2(j+1) U^(2j), whose coefficients
 * grow like (2j)! / kappa^2j: it reaches 300 m for the nominal step,
 * cancelled by an equally large A sinh + B cosh to leave a 5 cm motion.
 * That loses almost four digits of float32 and does not fit a Q16.16 at
 * all. The series about mid step has terms of the size of the motion
 * itself, falling factorially, and its homogeneous part needs no cosh or
 * sinh either.
 */
#include "gait.h"

#include <stddef.h>

#include "core_util.h"

/* q(c): quintic step 0 -> 1 over c in [-1, 1], zero rate and curvature at
 * both ends; beta(c) = (1 - c^2)^3: bump 0 -> 1 -> 0, flat to second order
 * at both ends. Coefficients in ascending powers of c. */
#define Q_N 6
#define BETA_N 7
static const real_t Q_COEF[Q_N] = { R(0.5f), R(0.9375f), R(0.0f), R(-0.625f), R(0.0f), R(0.1875f) };
static const real_t BETA_COEF[BETA_N] = { R(1.0f), R(0.0f), R(-3.0f), R(0.0f), R(3.0f), R(0.0f), R(-1.0f) };

/* ------------------------------------------------------------ params */

void gait_params_default(gait_params_t *p)
{
#define GAIT_DEFAULT_P(field, def, unit, why) p->field = R(def);
    GAIT_PARAM_TABLE(CU_DEFAULT_R, CU_DEFAULT_I, CU_NO_DERIVED, GAIT_DEFAULT_P)
#undef GAIT_DEFAULT_P
    robot_model_t m;
    robot_model_default(&m);
    p->ankle_height_m = m.ankle_height_m;
    p->gravity_m_s2 = m.gravity_m_s2;
    const real_t leg_kg = m.thigh_mass_kg + m.shank_mass_kg + m.foot_mass_kg;
    p->base_mass_kg = m.base_mass_kg + leg_kg;
    p->swing_mass_kg = leg_kg;
    /* Thigh and shank CoMs project onto 1/4 and 3/4 of the hip-ankle line
     * (with equal links the knee projects onto its middle), the foot's is
     * at the ankle: (1/4 + 3/4 + 1) / 3, weighted by mass. */
    p->swing_com_ratio = (m.thigh_mass_kg * R(0.25f) + m.shank_mass_kg * R(0.75f) + m.foot_mass_kg) / leg_kg;
    p->swing_com_dz_m = -(m.foot_mass_kg * R(0.5f) * m.ankle_height_m) / leg_kg;
    /* The knee bends forward off the hip-ankle line by e = sqrt(l1^2 - (l/2)^2)
     * (equal links), so the links' mid CoMs sit e/2 ahead of it; taken at the
     * walking leg's nominal length, the hip at z0 over an ankle at its foothold. */
    const real_t l = p->base_z_m - (p->ankle_height_m + p->pad_thickness_m - p->touchdown_depth_m);
    const real_t e2 = m.thigh_len_m * m.thigh_len_m - R(0.25f) * l * l;
    const real_t e = e2 > R(0.0f) ? real_sqrt(e2) : R(0.0f);
    p->swing_com_dx_m = R(0.5f) * e * (m.thigh_mass_kg + m.shank_mass_kg) / leg_kg;
}

static real_t clampf(real_t x, real_t lo, real_t hi, unsigned *flags)
{
    return cu_clamp_flag(x, lo, hi, flags, GAIT_PLAN_CLAMPED);
}

/* ------------------------------------------------------------ polynomials */

/* out = a * b; na + nb - 1 coefficients. */
static void poly_mul(const real_t *a, int na, const real_t *b, int nb, real_t *out)
{
    for (int i = 0; i < na + nb - 1; ++i) {
        out[i] = R(0.0f);
    }
    for (int i = 0; i < na; ++i) {
        for (int j = 0; j < nb; ++j) {
            out[i + j] += a[i] * b[j];
        }
    }
}

/* Second derivative: n - 2 coefficients (n >= 3). */
static void poly_d2(const real_t *a, int n, real_t *out)
{
    for (int i = 2; i < n; ++i) {
        out[i - 2] = (real_t)(i * (i - 1)) * a[i];
    }
}

/* Value, first and second derivative by Horner. */
static void poly_eval(const real_t *a, int n, real_t c, real_t *v, real_t *d, real_t *dd)
{
    real_t pv = a[n - 1], pd = R(0.0f), pdd = R(0.0f);
    for (int i = n - 2; i >= 0; --i) {
        pdd = pdd * c + pd;
        pd = pd * c + pv;
        pv = pv * c + a[i];
    }
    *v = pv;
    *d = pd;
    *dd = R(2.0f) * pdd;
}

void gait_swing_shape(real_t c, gait_swing_shape_t *out)
{
    c = real_clamp(real_sanitize(c), R(-1.0f), R(1.0f));
    poly_eval(Q_COEF, Q_N, c, &out->q, &out->dq, &out->ddq);
    poly_eval(BETA_COEF, BETA_N, c, &out->beta, &out->dbeta, &out->ddbeta);
}

/* ------------------------------------------------------------ one single support */

/* The swing ankle (relative to the support ankle) and the swing leg's
 * mass point as polynomials in c, for a swing from `from` to `to`. */
typedef struct {
    real_t xa[Q_N];       /* ankle x - p */
    real_t za[BETA_N];    /* ankle z */
    real_t xs[Q_N];       /* mass point x - p */
    real_t zs[BETA_N];    /* mass point z */
} swing_poly_t;

static void swing_poly(const gait_plan_t *pl, real_t from, real_t to, swing_poly_t *sp)
{
    const real_t r = pl->p.swing_com_ratio;
    for (int i = 0; i < Q_N; ++i) {
        sp->xa[i] = (to - from) * Q_COEF[i];
    }
    sp->xa[0] += from;
    for (int i = 0; i < BETA_N; ++i) {
        sp->za[i] = pl->swing_height_m * BETA_COEF[i];
    }
    sp->za[0] += pl->foothold_z_m;
    /* The hip on the mass point's line: from the midpoint of the support
     * and lift-off footholds to that of the support and landing ones,
     * linearly in time (gait.h). Relative to p: (from + to)/4 + (to - from)/4 c. */
    for (int i = 0; i < Q_N; ++i) {
        sp->xs[i] = r * sp->xa[i];
    }
    sp->xs[0] += (R(1.0f) - r) * R(0.25f) * (from + to) + pl->p.swing_com_dx_m;
    sp->xs[1] += (R(1.0f) - r) * R(0.25f) * (to - from);
    for (int i = 0; i < BETA_N; ++i) {
        sp->zs[i] = r * sp->za[i];
    }
    sp->zs[0] += (R(1.0f) - r) * pl->p.base_z_m + pl->p.swing_com_dz_m;
}

/* U(c) = (T/2)^2 u: with time derivatives (2/T)^2 d2/dc2,
 * U = k [(Zs_cc + g T^2/4) Xs - Xs_cc Zs]. */
static void forcing(const gait_plan_t *pl, const swing_poly_t *sp, real_t U[GAIT_UCOEF])
{
    real_t zcc[BETA_N - 2], xcc[Q_N - 2];
    real_t t1[GAIT_UCOEF], t2[GAIT_UCOEF];
    const real_t half_t = R(0.5f) * pl->p.t_ss_s;
    poly_d2(sp->zs, BETA_N, zcc);
    poly_d2(sp->xs, Q_N, xcc);
    zcc[0] += pl->p.gravity_m_s2 * half_t * half_t;
    poly_mul(zcc, BETA_N - 2, sp->xs, Q_N, t1);       /* degree 4 + 5 */
    poly_mul(xcc, Q_N - 2, sp->zs, BETA_N, t2);       /* degree 3 + 6 */
    for (int i = 0; i < GAIT_UCOEF; ++i) {
        U[i] = pl->k_u * (t1[i] - t2[i]);
    }
}

/* y_cc = kappa^2 y + U with y(0) = y0, y_c(0) = y1 (U may be NULL). */
static void series(real_t kappa2, real_t y0, real_t y1, const real_t *U, real_t y[GAIT_NCOEF])
{
    y[0] = y0;
    y[1] = y1;
    for (int n = 0; n + 2 < GAIT_NCOEF; ++n) {
        const real_t un = (U != NULL && n < GAIT_UCOEF) ? U[n] : R(0.0f);
        y[n + 2] = (kappa2 * y[n] + un) / (real_t)((n + 2) * (n + 1));
    }
}

/* (y, v, a) at c of a series, in physical units. */
static void series_state(const gait_plan_t *pl, const real_t y[GAIT_NCOEF], real_t c, real_t s[3])
{
    real_t v, d, dd;
    poly_eval(y, GAIT_NCOEF, c, &v, &d, &dd);
    s[0] = v;
    s[1] = pl->two_over_t_ss * d;
    s[2] = pl->two_over_t_ss * pl->two_over_t_ss * dd;
}

/* A boundary condition: sum over terms of k . (y, v, a)(c_at) = rhs. */
typedef struct {
    int n;
    real_t c[2];
    real_t k[2][3];
    real_t rhs;
} cond_t;

static real_t dot3(const real_t a[3], const real_t b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static real_t cond_apply(const gait_plan_t *pl, const cond_t *cd, const real_t y[GAIT_NCOEF])
{
    real_t acc = R(0.0f);
    for (int i = 0; i < cd->n; ++i) {
        real_t s[3];
        series_state(pl, y, cd->c[i], s);
        acc += dot3(cd->k[i], s);
    }
    return acc;
}

/* The corrected trapezoid rule of a double support of duration T from
 * state 0 to state 1 (gait.h): k0 . s0 + k1 . s1 = 0 with
 * k0 = (-1, -T/2, -T^2/12), k1 = (1, -T/2, T^2/12). */
static void ds_rule(real_t T, real_t k0[3], real_t k1[3])
{
    k0[0] = R(-1.0f);
    k0[1] = R(-0.5f) * T;
    k0[2] = -T * T / R(12.0f);
    k1[0] = R(1.0f);
    k1[1] = R(-0.5f) * T;
    k1[2] = T * T / R(12.0f);
}

static void cond_one(cond_t *cd, real_t c, const real_t k[3], real_t rhs)
{
    cd->n = 1;
    cd->c[0] = c;
    for (int i = 0; i < 3; ++i) {
        cd->k[0][i] = k[i];
    }
    cd->rhs = rhs;
}

/* One kind of single support up to its boundary values: the swing from
 * `from` to `to` (relative to p) and two boundary conditions, whose
 * right-hand sides solve_ss_finish takes. */
static void solve_ss_prepare(const gait_plan_t *pl, real_t from, real_t to, const cond_t cd[2],
                             gait_ss_prep_t *pr)
{
    swing_poly_t sp;
    real_t U[GAIT_UCOEF];
    const real_t kappa = R(0.5f) * pl->omega_rad_s * pl->p.t_ss_s;

    swing_poly(pl, from, to, &sp);
    forcing(pl, &sp, U);
    series(kappa * kappa, R(1.0f), R(0.0f), NULL, pr->ch);   /* cosh(kappa c) */
    series(kappa * kappa, R(0.0f), R(1.0f), NULL, pr->sh);   /* sinh(kappa c) / kappa */
    series(kappa * kappa, R(0.0f), R(0.0f), U, pr->pz);      /* the forced part, at rest at mid step */
    pr->a00 = cond_apply(pl, &cd[0], pr->ch);
    pr->a01 = cond_apply(pl, &cd[0], pr->sh);
    pr->a10 = cond_apply(pl, &cd[1], pr->ch);
    pr->a11 = cond_apply(pl, &cd[1], pr->sh);
    pr->pz0 = cond_apply(pl, &cd[0], pr->pz);
    pr->pz1 = cond_apply(pl, &cd[1], pr->pz);
    pr->swing_from_m = from;
    pr->swing_to_m = to;
}

/* The boundary solve for right-hand sides rhs0 and rhs1. */
static unsigned solve_ss_finish(const gait_plan_t *pl, const gait_ss_prep_t *pr, real_t rhs0, real_t rhs1,
                                gait_ss_plan_t *ss)
{
    unsigned flags = 0;
    const real_t a00 = pr->a00, a01 = pr->a01, a10 = pr->a10, a11 = pr->a11;
    const real_t b0 = rhs0 - pr->pz0;
    const real_t b1 = rhs1 - pr->pz1;
    const real_t det = a00 * a11 - a01 * a10;
    const real_t scale = real_abs(a00 * a11) + real_abs(a01 * a10);
    real_t x0 = R(0.0f), x1 = R(0.0f);
    /* Relative guard: the conditions in use are far from parallel
     * (|det| / scale is near 1); a degenerate pair keeps y = pz. */
    if (real_abs(det) > R(1e-4f) * scale && scale > R(0.0f)) {
        x0 = (b0 * a11 - b1 * a01) / det;
        x1 = (a00 * b1 - a10 * b0) / det;
    } else {
        flags |= GAIT_PLAN_SINGULAR;
    }
    for (int n = 0; n < GAIT_NCOEF; ++n) {
        ss->y[n] = x0 * pr->ch[n] + x1 * pr->sh[n] + pr->pz[n];
    }
    series_state(pl, ss->y, R(-1.0f), ss->start);
    series_state(pl, ss->y, R(1.0f), ss->end);
    ss->swing_from_m = pr->swing_from_m;
    ss->swing_to_m = pr->swing_to_m;
    return flags;
}

/* ------------------------------------------------------------ the plan */

real_t gait_foothold_x(const gait_plan_t *plan, int k)
{
    const int n = plan->p.n_steps;
    int j = k < 0 ? 0 : k;
    if (j > n - 1) {
        j = n > 0 ? n - 1 : 0;
    }
    return plan->p.foot_x_start_m + (real_t)j * plan->p.step_len_m;
}

real_t gait_ss_start_s(const gait_plan_t *plan, int k)
{
    return plan->p.t_init_s + (real_t)(k - 1) * plan->period_s;
}

/* The parameters within the table's ranges, in its order; flags what was
 * clamped. A landing is never planned deeper than the pad. The placement
 * fields are gait_plan_place's to bound. */
#define GAIT_PLACED(field, def, unit, why)
#define CU_PARAMS_T gait_params_t
static const cu_real_range_t real_ranges[] = {GAIT_PARAM_TABLE(CU_RANGE_R, CU_NO_ROW, CU_RANGE_D, GAIT_PLACED)};
static const cu_int_range_t int_ranges[] = {GAIT_PARAM_TABLE(CU_NO_ROW, CU_RANGE_I, CU_NO_DERIVED, GAIT_PLACED)};
#undef CU_PARAMS_T
#undef GAIT_PLACED

static unsigned clamp_params(gait_params_t *p)
{
    unsigned flags = cu_clamp_ranges(p, real_ranges, CU_COUNT(real_ranges), int_ranges, CU_COUNT(int_ranges),
                                     GAIT_PLAN_CLAMPED);
    p->touchdown_depth_m = clampf(p->touchdown_depth_m, R(0.0f), p->pad_thickness_m, &flags);
    return flags;
}

/* The plan's constants; every divisor is a clamped parameter, bounded
 * away from zero. */
static void derive_constants(gait_plan_t *plan)
{
    const gait_params_t *p = &plan->p;
    plan->omega_rad_s = real_sqrt(p->gravity_m_s2 / p->base_z_m);
    plan->k_u = p->swing_mass_kg / (p->base_mass_kg * p->base_z_m);
    plan->foothold_z_m = p->ankle_height_m + p->pad_thickness_m - p->touchdown_depth_m;
    plan->swing_height_m = p->clearance_m + p->touchdown_depth_m;
    plan->period_s = p->t_ss_s + p->t_ds_s;
    plan->inv_period_s = R(1.0f) / plan->period_s;
    plan->two_over_t_ss = R(2.0f) / p->t_ss_s;
    plan->inv_t_ds = R(1.0f) / p->t_ds_s;
    plan->inv_t_init = R(1.0f) / p->t_init_s;
    plan->inv_t_final = R(1.0f) / p->t_final_s;
    const int n = p->n_steps;
    plan->t_final_start_s = n > 0 ? gait_ss_start_s(plan, n) + p->t_ss_s : p->t_init_s;
    plan->t_end_s = plan->t_final_start_s + (n > 0 ? p->t_final_s : R(0.0f));
}

/* Middle step. The CoM, not the base, over the ankle: the knee's offset gives u
 * an even part, and the base's condition would leave every double support
 * braking (docs/gait.md, "Boundary conditions"). */
static unsigned prepare_middle_step(gait_plan_t *plan, const real_t k0[3], const real_t k1[3])
{
    const gait_params_t *p = &plan->p;
    const real_t L = p->step_len_m;
    const real_t pos[3] = { R(1.0f), R(0.0f), R(0.0f) };
    cond_t cd[2];
    swing_poly_t sp;
    gait_ss_prep_t pr;
    swing_poly(plan, -L, L, &sp);
    /* The two masses' CoM over the ankle at mid step: m0 (x0 - p) + m_s (xs - p) = 0 at c = 0. */
    cond_one(&cd[0], R(0.0f), pos, -p->swing_mass_kg / p->base_mass_kg * sp.xs[0]);
    /* The double support to an identical step L on: k0 . s(+1) + k1 . (s(-1) + (L, 0, 0)) = 0. */
    cd[1].n = 2;
    cd[1].c[0] = R(1.0f);
    cd[1].c[1] = R(-1.0f);
    for (int i = 0; i < 3; ++i) {
        cd[1].k[0][i] = k0[i];
        cd[1].k[1][i] = k1[i];
    }
    cd[1].rhs = -L;
    solve_ss_prepare(plan, -L, L, cd, &pr);
    return solve_ss_finish(plan, &pr, cd[0].rhs, cd[1].rhs, &plan->ss[GAIT_SS_MIDDLE]);
}

/* The first and last steps' conditions; their right-hand sides depend on where
 * the robot stands, so gait_plan_place supplies them. */
static void prepare_end_steps(gait_plan_t *plan, const real_t k0[3], const real_t k1[3])
{
    const gait_params_t *p = &plan->p;
    const real_t L = p->step_len_m;
    real_t ki0[3], ki1[3], kf0[3], kf1[3];
    cond_t cd[2];
    ds_rule(p->t_init_s, ki0, ki1);
    ds_rule(p->t_final_s, kf0, kf1);
    /* First step: from rest at the start offset through the initial double support, ki1 . s(-1) = off. */
    cond_one(&cd[0], R(-1.0f), ki1, R(0.0f));
    if (p->n_steps <= 1) {
        /* A single step, in place: on to the final rest. */
        cond_one(&cd[1], R(1.0f), kf0, R(0.0f));
        solve_ss_prepare(plan, R(0.0f), R(0.0f), cd, &plan->prep_first);
    } else {
        /* The rule towards a middle step's start L on: k0 . s(+1) = -L - k1 . start_middle. */
        cond_one(&cd[1], R(1.0f), k0, R(0.0f));
        solve_ss_prepare(plan, R(0.0f), L, cd, &plan->prep_first);
    }
    /* Last step (closing, beside the support foot): from the previous step's end L behind,
     * k1 . s(-1) = -L - k0 . end_prev, to the final rest, kf0 . s(+1) = -off. */
    cond_one(&cd[0], R(-1.0f), k1, R(0.0f));
    cond_one(&cd[1], R(1.0f), kf0, R(0.0f));
    solve_ss_prepare(plan, -L, R(0.0f), cd, &plan->prep_last);
}

unsigned gait_plan_prepare(gait_plan_t *plan, const gait_params_t *in)
{
    plan->p = *in;
    unsigned flags = clamp_params(&plan->p);
    derive_constants(plan);
    real_t k0[3], k1[3];
    ds_rule(plan->p.t_ds_s, k0, k1);
    flags |= prepare_middle_step(plan, k0, k1);
    prepare_end_steps(plan, k0, k1);
    return flags;
}

unsigned gait_plan_place(gait_plan_t *plan, real_t base_x_start_m, real_t base_z_start_m, real_t foot_x_start_m)
{
    unsigned flags = 0;
    gait_params_t *p = &plan->p;
    p->base_z_start_m = clampf(base_z_start_m, R(0.3f), R(0.8f), &flags);
    p->base_x_start_m = clampf(base_x_start_m, R(-100.0f), R(100.0f), &flags);
    p->foot_x_start_m = clampf(foot_x_start_m, p->base_x_start_m - R(0.2f), p->base_x_start_m + R(0.2f), &flags);
    const int n = p->n_steps;
    const real_t L = p->step_len_m;
    /* The base's offset from the feet at the start, kept at the end. */
    const real_t off = p->base_x_start_m - p->foot_x_start_m;
    plan->x_rest_m = gait_foothold_x(plan, n) + off;
    real_t k0[3], k1[3];
    ds_rule(p->t_ds_s, k0, k1);
    flags |= solve_ss_finish(plan, &plan->prep_first, off,
                             n <= 1 ? -off : -L - dot3(k1, plan->ss[GAIT_SS_MIDDLE].start),
                             &plan->ss[GAIT_SS_FIRST]);
    const gait_ss_plan_t *prev = &plan->ss[n == 2 ? GAIT_SS_FIRST : GAIT_SS_MIDDLE];
    flags |= solve_ss_finish(plan, &plan->prep_last, -L - dot3(k0, prev->end), -off, &plan->ss[GAIT_SS_LAST]);
    return flags;
}

unsigned gait_plan(gait_plan_t *plan, const gait_params_t *in)
{
    const unsigned flags = gait_plan_prepare(plan, in);
    return flags | gait_plan_place(plan, in->base_x_start_m, in->base_z_start_m, in->foot_x_start_m);
}

/* ------------------------------------------------------------ evaluation */

/* Quintic Hermite from (x0, v0, a0) to (x0 + dx, v1, a1) over T, at tau:
 * returns x - x0, v and a. */
static void hermite5(real_t v0, real_t a0, real_t dx, real_t v1, real_t a1, real_t T, real_t inv_t, real_t tau,
                     real_t out[3])
{
    const real_t s = real_clamp(tau * inv_t, R(0.0f), R(1.0f));
    const real_t D = dx - v0 * T - R(0.5f) * a0 * T * T;
    const real_t V = (v1 - v0 - a0 * T) * T;
    const real_t A = (a1 - a0) * T * T;
    const real_t c3 = R(10.0f) * D - R(4.0f) * V + R(0.5f) * A;
    const real_t c4 = R(-15.0f) * D + R(7.0f) * V - A;
    const real_t c5 = R(6.0f) * D - R(3.0f) * V + R(0.5f) * A;
    const real_t s2 = s * s;
    out[0] = v0 * T * s + R(0.5f) * a0 * T * T * s2 + s2 * s * (c3 + s * (c4 + s * c5));
    out[1] = (v0 * T + a0 * T * T * s + s2 * (R(3.0f) * c3 + s * (R(4.0f) * c4 + s * R(5.0f) * c5))) * inv_t;
    out[2] = (a0 * T * T + s * (R(6.0f) * c3 + s * (R(12.0f) * c4 + s * R(20.0f) * c5))) * inv_t * inv_t;
}

static void state_zero(gait_state_t *s)
{
    s->x_m = s->z_m = s->pitch_rad = R(0.0f);
    s->xd_m_s = s->zd_m_s = s->pitchd_rad_s = R(0.0f);
    s->xdd_m_s2 = s->zdd_m_s2 = s->pitchdd_rad_s2 = R(0.0f);
}

static void set_x(gait_state_t *s, real_t x, real_t v, real_t a)
{
    s->x_m = x;
    s->xd_m_s = v;
    s->xdd_m_s2 = a;
}

static const gait_ss_plan_t *ss_of(const gait_plan_t *plan, int k)
{
    const int n = plan->p.n_steps;
    if (k <= 1) {
        return &plan->ss[GAIT_SS_FIRST];
    }
    return &plan->ss[k >= n ? GAIT_SS_LAST : GAIT_SS_MIDDLE];
}

/* Right swings in odd steps, left in even ones. */
static int landing_leg(int k) { return (k & 1) ? LEG_RIGHT : LEG_LEFT; }

/* What every segment starts from: the base at rest at z0, both feet down. */
static void eval_defaults(const gait_plan_t *plan, gait_ref_t *out)
{
    state_zero(&out->base);
    out->base.z_m = plan->p.base_z_m;
    out->phase = GAIT_PHASE_DS;
    out->support = GAIT_SUPPORT_BOTH;
    out->swing_leg = -1;
    out->done = 0;
    out->swing_com_x_m = out->swing_com_z_m = R(0.0f);
    out->swing_com_xd_m_s = out->swing_com_zd_m_s = R(0.0f);
    out->swing_com_xdd_m_s2 = out->swing_com_zdd_m_s2 = R(0.0f);
    out->u_m_s2 = R(0.0f);
    out->foothold_z_m = plan->foothold_z_m;
}

/* Initial double support: the base lowered to z0 (quintic, rest to rest)
 * while x leaves rest towards the first step's start. */
static void eval_init(const gait_plan_t *plan, real_t t, gait_ref_t *out)
{
    const gait_params_t *p = &plan->p;
    const real_t s = t * plan->inv_t_init;
    real_t qv, qd, qdd, h[3];
    const real_t dz = p->base_z_m - p->base_z_start_m;
    const real_t c = R(2.0f) * s - R(1.0f);
    poly_eval(Q_COEF, Q_N, c, &qv, &qd, &qdd);
    out->base.z_m = p->base_z_start_m + dz * qv;
    out->base.zd_m_s = dz * qd * R(2.0f) * plan->inv_t_init;
    out->base.zdd_m_s2 = dz * qdd * R(4.0f) * plan->inv_t_init * plan->inv_t_init;
    if (p->n_steps > 0) {
        const gait_ss_plan_t *f = &plan->ss[GAIT_SS_FIRST];
        const real_t dx = (p->foot_x_start_m - p->base_x_start_m) + f->start[0];
        hermite5(R(0.0f), R(0.0f), dx, f->start[1], f->start[2], p->t_init_s, plan->inv_t_init, t, h);
    } else {
        h[0] = h[1] = h[2] = R(0.0f);
    }
    set_x(&out->base, p->base_x_start_m + h[0], h[1], h[2]);
    out->segment = GAIT_SEG_INIT;
    out->step = 0;
    out->steps_done = 0;
    out->phase_time_s = t;
    out->phase_duration_s = p->t_init_s;
}

/* The swing foot and the swing leg's CoM of single support k at c in
 * [-1, 1], and the forcing u they put on the base's pendulum (Eq. 12). */
static void eval_swing(const gait_plan_t *plan, const gait_ss_plan_t *ss, real_t pk, int sw, real_t c,
                       gait_ref_t *out)
{
    const real_t w1 = plan->two_over_t_ss, w2 = w1 * w1;
    swing_poly_t sp;
    real_t xa, xad, xadd, za, zad, zadd, xs, xsd, xsdd, zs, zsd, zsdd;
    swing_poly(plan, ss->swing_from_m, ss->swing_to_m, &sp);
    poly_eval(sp.xa, Q_N, c, &xa, &xad, &xadd);
    poly_eval(sp.za, BETA_N, c, &za, &zad, &zadd);
    poly_eval(sp.xs, Q_N, c, &xs, &xsd, &xsdd);
    poly_eval(sp.zs, BETA_N, c, &zs, &zsd, &zsdd);
    for (int leg = 0; leg < 2; ++leg) {
        state_zero(&out->foot[leg]);
    }
    out->foot[sw].x_m = pk + xa;
    out->foot[sw].xd_m_s = w1 * xad;
    out->foot[sw].xdd_m_s2 = w2 * xadd;
    out->foot[sw].z_m = za;
    out->foot[sw].zd_m_s = w1 * zad;
    out->foot[sw].zdd_m_s2 = w2 * zadd;
    out->foot[cu_other_leg(sw)].x_m = pk;
    out->foot[cu_other_leg(sw)].z_m = plan->foothold_z_m;
    out->swing_com_x_m = pk + xs;
    out->swing_com_z_m = zs;
    out->swing_com_xd_m_s = w1 * xsd;
    out->swing_com_zd_m_s = w1 * zsd;
    out->swing_com_xdd_m_s2 = w2 * xsdd;
    out->swing_com_zdd_m_s2 = w2 * zsdd;
    out->u_m_s2 = plan->k_u * ((w2 * zsdd + plan->p.gravity_m_s2) * xs - w2 * xsdd * zs);
}

/* Single support k at tau into its period: the base on the GCIPM series
 * about the supporting foot at p_(k-1). */
static void eval_single_support(const gait_plan_t *plan, int k, real_t tau, gait_ref_t *out)
{
    const gait_params_t *p = &plan->p;
    const gait_ss_plan_t *ss = ss_of(plan, k);
    const real_t pk = gait_foothold_x(plan, k - 1);
    const real_t c = real_clamp(tau * plan->two_over_t_ss - R(1.0f), R(-1.0f), R(1.0f));
    const int sw = landing_leg(k);
    real_t s[3];
    series_state(plan, ss->y, c, s);
    set_x(&out->base, pk + s[0], s[1], s[2]);
    out->phase = GAIT_PHASE_SS;
    out->segment = GAIT_SEG_SS;
    out->support = (sw == LEG_RIGHT) ? GAIT_SUPPORT_LEFT : GAIT_SUPPORT_RIGHT;
    out->swing_leg = sw;
    out->phase_time_s = real_clamp(tau, R(0.0f), p->t_ss_s);
    out->phase_duration_s = p->t_ss_s;
    out->steps_done = k - 1;
    out->support_x_m = pk;
    eval_swing(plan, ss, pk, sw, c, out);
    out->foothold_x_m[sw] = gait_foothold_x(plan, k);
    out->foothold_x_m[cu_other_leg(sw)] = pk;
    out->liftoff_x_m = pk + ss->swing_from_m;
    out->step = k;
    out->base.z_m = p->base_z_m;
}

/* Double support after step k at tau into its period, towards step k + 1
 * (L further): the base on a quintic between the two series' ends. */
static void eval_double_support(const gait_plan_t *plan, int k, real_t tau, gait_ref_t *out)
{
    const gait_params_t *p = &plan->p;
    const gait_ss_plan_t *ss = ss_of(plan, k);
    const gait_ss_plan_t *nx = ss_of(plan, k + 1);
    const real_t pk = gait_foothold_x(plan, k - 1);
    const real_t dx = p->step_len_m + nx->start[0] - ss->end[0];
    real_t h[3];
    hermite5(ss->end[1], ss->end[2], dx, nx->start[1], nx->start[2], p->t_ds_s, plan->inv_t_ds, tau - p->t_ss_s, h);
    set_x(&out->base, pk + ss->end[0] + h[0], h[1], h[2]);
    out->segment = GAIT_SEG_DS;
    out->phase_time_s = real_clamp(tau - p->t_ss_s, R(0.0f), p->t_ds_s);
    out->phase_duration_s = p->t_ds_s;
}

/* Final double support, tau into it: the base to rest at x_rest. */
static void eval_final(const gait_plan_t *plan, real_t tau, gait_ref_t *out)
{
    const gait_params_t *p = &plan->p;
    const int n = p->n_steps;
    const gait_ss_plan_t *ss = ss_of(plan, n);
    const real_t pn = gait_foothold_x(plan, n - 1);
    const real_t dx = plan->x_rest_m - pn - ss->end[0];
    real_t h[3];
    hermite5(ss->end[1], ss->end[2], dx, R(0.0f), R(0.0f), p->t_final_s, plan->inv_t_final, tau, h);
    set_x(&out->base, pn + ss->end[0] + h[0], h[1], h[2]);
    out->segment = GAIT_SEG_FINAL;
    out->phase_time_s = real_clamp(tau, R(0.0f), p->t_final_s);
    out->phase_duration_s = p->t_final_s;
}

/* Any double support (the initial one too): both feet at their footholds,
 * the one that landed in step k and the other in step k - 1. */
static void eval_feet_down(const gait_plan_t *plan, int k, gait_ref_t *out)
{
    out->step = k;
    out->steps_done = k;
    const int lk = k > 0 ? landing_leg(k) : LEG_RIGHT;
    out->foothold_x_m[lk] = gait_foothold_x(plan, k);
    out->foothold_x_m[cu_other_leg(lk)] = gait_foothold_x(plan, k - 1);
    for (int leg = 0; leg < 2; ++leg) {
        state_zero(&out->foot[leg]);
        out->foot[leg].x_m = out->foothold_x_m[leg];
        out->foot[leg].z_m = plan->foothold_z_m;
    }
    /* The foot that lifts next stands where step k - 1 put it. */
    out->liftoff_x_m = gait_foothold_x(plan, k - 1);
    out->support_x_m = R(0.5f) * (out->foothold_x_m[0] + out->foothold_x_m[1]);
}

void gait_eval(const gait_plan_t *plan, real_t t_in, gait_ref_t *out)
{
    const gait_params_t *p = &plan->p;
    const int n = p->n_steps;
    const real_t t = real_clamp(real_sanitize(t_in), R(0.0f), plan->t_end_s + R(1e6f));
    int k = n;   /* the step of a single support, or the one before a double support */

    eval_defaults(plan, out);
    if (t < p->t_init_s) {
        k = 0;
        eval_init(plan, t, out);
    } else if (t < plan->t_final_start_s) {
        /* Walking: single support k, or the double support after it. The
         * floor of a non-negative, bounded quotient; rounding at a
         * boundary is absorbed by the clamps on k and tau. */
        const real_t rel = t - p->t_init_s;
        k = (int)(rel * plan->inv_period_s) + 1;
        k = k < 1 ? 1 : (k > n ? n : k);
        const real_t tau = real_clamp(rel - (real_t)(k - 1) * plan->period_s, R(0.0f), plan->period_s);
        if (tau < p->t_ss_s || k == n) {
            eval_single_support(plan, k, tau, out);
            return;
        }
        eval_double_support(plan, k, tau, out);
    } else if (t < plan->t_end_s) {
        eval_final(plan, t - plan->t_final_start_s, out);
    } else {
        out->base.x_m = plan->x_rest_m;
        out->segment = GAIT_SEG_DONE;
        out->done = 1;
        out->phase_time_s = t - plan->t_end_s;
        out->phase_duration_s = R(0.0f);
    }
    eval_feet_down(plan, k, out);
}

/* ------------------------------------------------------------ touchdown */

void gait_contact_default(gait_contact_params_t *p)
{
    GAIT_CONTACT_PARAM_TABLE(CU_DEFAULT_R, CU_DEFAULT_I)
}

#define CU_PARAMS_T gait_contact_params_t
static const cu_real_range_t contact_real_ranges[] = {GAIT_CONTACT_PARAM_TABLE(CU_RANGE_R, CU_NO_ROW)};
static const cu_int_range_t contact_int_ranges[] = {GAIT_CONTACT_PARAM_TABLE(CU_NO_ROW, CU_RANGE_I)};
#undef CU_PARAMS_T

unsigned gait_contact_params_clamp(gait_contact_params_t *p)
{
    return cu_clamp_ranges(p, contact_real_ranges, CU_COUNT(contact_real_ranges), contact_int_ranges,
                           CU_COUNT(contact_int_ranges), 1u);
}

void gait_contact_reset(gait_contact_t *c, int in_contact)
{
    c->in_contact = in_contact ? 1 : 0;
    c->count = 0;
}

int gait_contact_update(const gait_contact_params_t *p, gait_contact_t *c, real_t fz_n)
{
    if (cu_is_nan(fz_n)) {
        c->count = 0;
        return GAIT_CONTACT_NONE;
    }
    if (!c->in_contact) {
        if (fz_n > p->on_n) {
            if (++c->count >= p->on_cycles) {
                c->in_contact = 1;
                c->count = 0;
                return GAIT_CONTACT_TOUCHDOWN;
            }
        } else {
            c->count = 0;
        }
    } else {
        /* With off_n above on_n by mistake, the lower one still gates the
         * lift-off, so the state cannot chatter on one sample. */
        const real_t off = p->off_n < p->on_n ? p->off_n : p->on_n;
        if (fz_n < off) {
            if (++c->count >= p->off_cycles) {
                c->in_contact = 0;
                c->count = 0;
                return GAIT_CONTACT_LIFTOFF;
            }
        } else {
            c->count = 0;
        }
    }
    return GAIT_CONTACT_NONE;
}
