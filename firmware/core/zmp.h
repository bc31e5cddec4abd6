/* Sensed ZMP from the foot force/torque sensors (docs/estimation.md).
 *
 * Each sensor reports the ground-on-foot wrench at its ankle (fx, fz, my),
 * the ankle at (x_a, z_a) above the ground; a foot's centre of pressure is
 * x_a - (my + z_a fx) / fz and the robot's ZMP the fz-weighted mean, the
 * paper's Eq. 8 with heights from the ground. zmp_sense computes it with
 * no per-foot division: only the sum is divided, by at least total_min_n.
 *
 * A foot counts only above foot_min_n, and the ZMP is valid only when the
 * load reaches total_min_n: otherwise x_m is a bounded placeholder (the
 * ankles' midpoint) a consumer must not act on. A foot's moment is held so
 * that its CoP stays within its sole (flagged). A NaN drops the foot, a huge
 * value is clamped (flagged): the output is always finite. zmp_relative
 * puts it relative to the supporting ankle; the band is the compensator's
 * (zmp_comp.h), its one home.
 * Parameters: ZMP_PARAM_TABLE below, their one home; each call takes them
 * as zmp_params_clamp leaves them (the caller clamps once).
 */
#ifndef BIPED_CORE_ZMP_H
#define BIPED_CORE_ZMP_H

#include "core_util.h"
#include "robot_model.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One foot: the sensor's wrench and where the estimator puts the ankle. */
typedef struct {
    real_t fx_n, fz_n, my_nm;     /* ground on foot, world axes, about the ankle */
    real_t ankle_x_m, ankle_z_m;  /* world; z is the height above the ground */
} zmp_foot_t;

/* The hard floor under both load thresholds, whatever the parameters say:
 * zmp_sense divides by at least this much. */
#define ZMP_FOOT_MIN_FLOOR_N 0.5f

/* The parameter table (field, default, unit, range, reason), the one home of each
 * number. R: a real, D: a real derived from the robot model by zmp_params_default
 * (its range only). zmp_params_clamp keeps total_min_n at least foot_min_n. */
#define ZMP_PARAM_TABLE(R, D)                                                                                     \
    R(foot_min_n, 2.0f, "N", ZMP_FOOT_MIN_FLOOR_N, 100.0f, "above an unloaded sensor's offset, small beside a foot's load") \
    R(total_min_n, 20.0f, "N", ZMP_FOOT_MIN_FLOOR_N, 500.0f, "an eighth of the weight: below it, flight or lift-off") \
    D(sole_heel_m, "m", 0.0f, 0.2f, "the robot model's sole behind the ankle")                                    \
    D(sole_toe_m, "m", 0.0f, 0.2f, "... and ahead of it")                                                         \
    R(cop_margin_m, 0.01f, "m", 0.0f, 0.1f, "the plant's CoP, on the ground plane, lies slightly past the sole")  \
    R(force_max_n, 1500.0f, "N", 1.0f, 5000.0f, "|fx|, |fz| within the F/T frame's range")                        \
    R(moment_max_nm, 60.0f, "N.m", 1.0f, 500.0f, "|my| within the F/T frame's range")                             \
    R(pos_max_m, 1000.0f, "m", 1.0f, 1000.0f, "|ankle x| within the workspace")

typedef struct {
    real_t foot_min_n;      /* a foot contributes above this load */
    real_t total_min_n;     /* the ZMP is defined above this total */
    real_t sole_heel_m;     /* sole extent behind the ankle */
    real_t sole_toe_m;      /* sole extent ahead of the ankle */
    real_t cop_margin_m;    /* a foot's CoP may lie this far outside its sole */
    real_t force_max_n;     /* |fx|, fz clamp (the sensor's range) */
    real_t moment_max_nm;   /* |my| clamp */
    real_t pos_max_m;       /* |ankle x| clamp (the workspace) */
} zmp_params_t;

enum { ZMP_FOOT_LEFT = 1u << LEG_LEFT, ZMP_FOOT_RIGHT = 1u << LEG_RIGHT };

typedef struct {
    real_t x_m;           /* sensed ZMP, world x on the ground (a placeholder unless valid) */
    real_t fz_total_n;    /* vertical load of the contributing feet, 0..2 force_max_n */
    real_t cop_x_m[2];    /* each foot's CoP; its ankle x when it does not contribute */
    unsigned feet;        /* ZMP_FOOT_* bits of the contributing feet */
    int valid;            /* 1 when fz_total_n >= total_min_n */
    int saturated;        /* a foot's CoP was held at its sole's edge plus margin */
    int bad_input;        /* a NaN dropped a foot, or a value was clamped to its range */
} zmp_result_t;

/* The table's defaults; the sole from the robot model m. */
void zmp_params_default(zmp_params_t *p, const robot_model_t *m);
/* Each field of the table within its range (NaN read as 0), the load
 * thresholds over ZMP_FOOT_MIN_FLOOR_N and the total at least the foot's;
 * returns 1 if one was changed. */
unsigned zmp_params_clamp(zmp_params_t *p);

void zmp_sense(const zmp_params_t *p, const zmp_foot_t feet[2], zmp_result_t *out);

/* x_zmp - support_ankle_x, clamped to +-1 m; 0 (the ankle itself) when the
 * ZMP is not valid. */
real_t zmp_relative(const zmp_result_t *z, real_t support_ankle_x_m);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_CORE_ZMP_H */
