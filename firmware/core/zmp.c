#include "zmp.h"

#include "core_util.h"

/* The ankle of a foot on the ground is within a leg's length of it; a
 * larger height is a bad estimate, and bounding it bounds z_a * fx. */
#define ZMP_ANKLE_Z_MAX_M R(1.0f)
/* Hard floors under the load thresholds, whatever the parameters say: the
 * divisions below are by at least this much. */
#define ZMP_FOOT_MIN_FLOOR_N R(0.5f)

void zmp_params_default(zmp_params_t *p, const robot_model_t *m)
{
    /* 2 N is above the F/T frame's 0.05 N resolution and a realistic
     * offset of an unloaded sensor, and small against a foot's share of
     * the 157 N weight: a foot crossing it moves the ZMP by at most
     * 2 N / fz_total times the distance between the ankles. */
    p->foot_min_n = R(2.0f);
    /* 20 N is an eighth of the weight: below it the robot is in flight or
     * lifting off, and the ZMP would be the ratio of two small numbers. */
    p->total_min_n = R(20.0f);
    p->sole_heel_m = m->sole_heel_m;
    p->sole_toe_m = m->sole_toe_m;
    /* The plant's CoP is taken on the ground plane, under the sole points:
     * a horizontal force at the pad moves it slightly past the sole's edge
     * (fx / fz times the sole's height, a few mm at most). */
    p->cop_margin_m = R(0.01f);
    /* FOOT_FT_* ranges: Fx +-1500 N, Fz -500..1500 N, My +-60 N.m. */
    p->force_max_n = R(1500.0f);
    p->moment_max_nm = R(60.0f);
    p->pos_max_m = R(1000.0f);
}

/* The parameters as one call uses them, each within its range. */
typedef struct {
    real_t foot_min, total_min, heel, toe, fmax, mmax, xmax;
} zmp_limits_t;

static zmp_limits_t zmp_limits(const zmp_params_t *p)
{
    zmp_limits_t l;
    l.foot_min = p->foot_min_n > ZMP_FOOT_MIN_FLOOR_N ? p->foot_min_n : ZMP_FOOT_MIN_FLOOR_N;
    l.total_min = p->total_min_n > l.foot_min ? p->total_min_n : l.foot_min;
    l.heel = real_clamp(real_sanitize(p->sole_heel_m), R(0.0f), R(0.2f)) +
             real_clamp(real_sanitize(p->cop_margin_m), R(0.0f), R(0.1f));
    l.toe = real_clamp(real_sanitize(p->sole_toe_m), R(0.0f), R(0.2f)) +
            real_clamp(real_sanitize(p->cop_margin_m), R(0.0f), R(0.1f));
    l.fmax = real_clamp(real_sanitize(p->force_max_n), R(1.0f), R(5000.0f));
    l.mmax = real_clamp(real_sanitize(p->moment_max_nm), R(1.0f), R(500.0f));
    l.xmax = real_clamp(real_sanitize(p->pos_max_m), R(1.0f), R(1000.0f));
    return l;
}

/* One foot's readings within their ranges. */
typedef struct {
    real_t fx, fz, my, xa, za;
    int usable_x;      /* the ankle x is a number (for the placeholder) */
    int use;           /* the foot contributes */
} zmp_reading_t;

/* A foot with any NaN is dropped (nothing of it can be trusted); the rest
 * is clamped to its range. Both set *bad. */
static zmp_reading_t zmp_reading(const zmp_limits_t *l, const zmp_foot_t *f, unsigned *bad)
{
    zmp_reading_t r;
    r.usable_x = !cu_is_nan(f->ankle_x_m);
    r.xa = r.usable_x ? cu_clamp_flag(f->ankle_x_m, -l->xmax, l->xmax, bad, 1u) : R(0.0f);
    if (cu_is_nan(f->fx_n) || cu_is_nan(f->fz_n) || cu_is_nan(f->my_nm) || cu_is_nan(f->ankle_x_m) ||
        cu_is_nan(f->ankle_z_m)) {
        *bad = 1u;
        r.use = 0;
        r.fx = r.fz = r.my = r.za = R(0.0f);
        return r;
    }
    r.fx = cu_clamp_flag(f->fx_n, -l->fmax, l->fmax, bad, 1u);
    r.fz = cu_clamp_flag(f->fz_n, -l->fmax, l->fmax, bad, 1u);
    r.my = cu_clamp_flag(f->my_nm, -l->mmax, l->mmax, bad, 1u);
    r.za = cu_clamp_flag(f->ankle_z_m, -ZMP_ANKLE_Z_MAX_M, ZMP_ANKLE_Z_MAX_M, bad, 1u);
    r.use = r.fz >= l->foot_min;
    return r;
}

void zmp_sense(const zmp_params_t *p, const zmp_foot_t feet[2], zmp_result_t *out)
{
    const zmp_limits_t l = zmp_limits(p);
    zmp_reading_t r[2];
    unsigned bad = 0u;
    for (int i = 0; i < 2; ++i) {
        r[i] = zmp_reading(&l, &feet[i], &bad);
    }
    out->saturated = 0;
    out->bad_input = bad != 0u;
    out->feet = 0u;

    /* Positions are accumulated relative to a contributing ankle, so that
     * the sums stay small (and float keeps its resolution) however far the
     * robot has walked: the same reason the fbd model works relative to the
     * base. */
    const real_t x_ref = r[LEG_LEFT].use ? r[LEG_LEFT].xa : r[LEG_RIGHT].xa;
    real_t sum_fz = R(0.0f);
    real_t sum_moment = R(0.0f);   /* sum of fz * (cop - x_ref) */
    for (int i = 0; i < 2; ++i) {
        out->cop_x_m[i] = r[i].xa;
        if (!r[i].use) {
            continue;
        }
        /* fz times the CoP's offset from the ankle, held inside the sole:
         * a contact that only pushes cannot press outside its own sole. */
        const real_t arm_raw = -(r[i].my + r[i].za * r[i].fx);
        const real_t arm = real_clamp(arm_raw, -l.heel * r[i].fz, l.toe * r[i].fz);
        if (arm != arm_raw) {
            out->saturated = 1;
        }
        out->cop_x_m[i] = r[i].xa + arm / r[i].fz;   /* fz >= foot_min >= 0.5 N */
        sum_fz += r[i].fz;
        sum_moment += r[i].fz * (r[i].xa - x_ref) + arm;
        out->feet |= 1u << i;
    }

    out->fz_total_n = sum_fz;
    out->valid = sum_fz >= l.total_min;
    if (out->valid) {
        /* A load-weighted mean of points within the soles: bounded by the
         * feet themselves. sum_fz >= total_min >= 0.5 N. */
        out->x_m = x_ref + sum_moment / sum_fz;
    } else if (r[LEG_LEFT].usable_x && r[LEG_RIGHT].usable_x) {
        out->x_m = R(0.5f) * (r[LEG_LEFT].xa + r[LEG_RIGHT].xa);
    } else {
        out->x_m = r[LEG_LEFT].usable_x ? r[LEG_LEFT].xa : r[LEG_RIGHT].xa;
    }
}

real_t zmp_relative(const zmp_result_t *z, real_t support_ankle_x_m)
{
    if (!z->valid) {
        return R(0.0f);
    }
    return real_clamp(real_sanitize(z->x_m - support_ankle_x_m), R(-1.0f), R(1.0f));
}

zmp_band_t zmp_band(const zmp_result_t *z, real_t support_ankle_x_m, real_t band_m)
{
    if (!z->valid || cu_is_nan(support_ankle_x_m)) {
        return ZMP_BAND_UNDEFINED;
    }
    const real_t half = R(0.5f) * real_clamp(real_sanitize(band_m), R(0.0f), R(0.5f));
    const real_t rel = zmp_relative(z, support_ankle_x_m);
    if (rel > half) {
        return ZMP_BAND_AHEAD;
    }
    if (rel < -half) {
        return ZMP_BAND_BEHIND;
    }
    return ZMP_BAND_INSIDE;
}

int zmp_in_band(const zmp_result_t *z, real_t support_ankle_x_m, real_t band_m)
{
    return zmp_band(z, support_ankle_x_m, band_m) == ZMP_BAND_INSIDE;
}
