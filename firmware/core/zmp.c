#include "zmp.h"

#include "core_util.h"

/* The ankle of a foot on the ground is within a leg's length of it; a
 * larger height is a bad estimate, and bounding it bounds z_a * fx. */
#define ZMP_ANKLE_Z_MAX_M R(1.0f)

void zmp_params_default(zmp_params_t *p, const robot_model_t *m)
{
    ZMP_PARAM_TABLE(CU_DEFAULT_R, CU_NO_DERIVED)
    /* Derived: the sole is the robot model's. */
    p->sole_heel_m = m->sole_heel_m;
    p->sole_toe_m = m->sole_toe_m;
}

#define CU_PARAMS_T zmp_params_t
static const cu_real_range_t real_ranges[] = {ZMP_PARAM_TABLE(CU_RANGE_R, CU_RANGE_D)};
#undef CU_PARAMS_T

unsigned zmp_params_clamp(zmp_params_t *p)
{
    const unsigned flags = cu_clamp_ranges(p, real_ranges, CU_COUNT(real_ranges), NULL, 0, 1u);
    /* The divisions' floor whatever the table's ranges say (NaN too), and
     * the total never below one foot's threshold. */
    const real_t floor_n = R(ZMP_FOOT_MIN_FLOOR_N);
    const real_t foot_min = p->foot_min_n > floor_n ? p->foot_min_n : floor_n;
    const real_t total_min = p->total_min_n > foot_min ? p->total_min_n : foot_min;
    const unsigned held = (foot_min != p->foot_min_n || total_min != p->total_min_n) ? 1u : 0u;
    p->foot_min_n = foot_min;
    p->total_min_n = total_min;
    return flags | held;
}

/* The parameters as one call uses them: a copy held to the table. */
typedef struct {
    real_t foot_min, total_min, heel, toe, fmax, mmax, xmax;
} zmp_limits_t;

static zmp_limits_t zmp_limits(const zmp_params_t *p)
{
    return (zmp_limits_t){
        .foot_min = p->foot_min_n, .total_min = p->total_min_n,
        .heel = p->sole_heel_m + p->cop_margin_m, .toe = p->sole_toe_m + p->cop_margin_m,
        .fmax = p->force_max_n, .mmax = p->moment_max_nm, .xmax = p->pos_max_m,
    };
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

    /* Relative to a contributing ankle, the sums stay small (and float keeps
     * its resolution) however far the robot has walked; fbd works relative
     * to the base for the same reason. */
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
