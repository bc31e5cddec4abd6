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
 * value is clamped (flagged): the output is always finite. zmp_band and
 * zmp_relative judge it against the band around the supporting ankle.
 */
#ifndef BIPED_CORE_ZMP_H
#define BIPED_CORE_ZMP_H

#include "robot_model.h"

#ifdef __cplusplus
extern "C" {
#endif

/* One foot: the sensor's wrench and where the estimator puts the ankle. */
typedef struct {
    real_t fx_n, fz_n, my_nm;     /* ground on foot, world axes, about the ankle */
    real_t ankle_x_m, ankle_z_m;  /* world; z is the height above the ground */
} zmp_foot_t;

typedef struct {
    real_t foot_min_n;      /* a foot contributes above this load: 0.5..100 N */
    real_t total_min_n;     /* the ZMP is defined above this total: foot_min_n..500 N */
    real_t sole_heel_m;     /* sole extent behind the ankle, 0..0.2 */
    real_t sole_toe_m;      /* sole extent ahead of the ankle, 0..0.2 */
    real_t cop_margin_m;    /* a foot's CoP may lie this far outside its sole, 0..0.1 */
    real_t force_max_n;     /* |fx|, fz clamp (the sensor's range), 1..5000 N */
    real_t moment_max_nm;   /* |my| clamp, 1..500 N.m */
    real_t pos_max_m;       /* |ankle x| clamp (the workspace), 1..1000 m */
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

/* Where the ZMP lies against a band around a support ankle. */
typedef enum {
    ZMP_BAND_BEHIND = -1,    /* x_rel < -band/2 */
    ZMP_BAND_INSIDE = 0,     /* -band/2 <= x_rel <= band/2 */
    ZMP_BAND_AHEAD = 1,      /* x_rel > band/2 */
    ZMP_BAND_UNDEFINED = 2   /* the ZMP is not valid */
} zmp_band_t;

/* foot_min 2 N, total_min 20 N, the model's sole, margin 1 cm, the F/T
 * frame's ranges. */
void zmp_params_default(zmp_params_t *p, const robot_model_t *m);

void zmp_sense(const zmp_params_t *p, const zmp_foot_t feet[2], zmp_result_t *out);

/* x_zmp - support_ankle_x, clamped to +-1 m; 0 (the ankle itself) when the
 * ZMP is not valid. */
real_t zmp_relative(const zmp_result_t *z, real_t support_ankle_x_m);

/* The band is [-band_m/2, +band_m/2] around the support ankle (the
 * paper's 7 cm read as +-3.5 cm). band_m is clamped to 0..0.5 m, NaN to 0. */
zmp_band_t zmp_band(const zmp_result_t *z, real_t support_ankle_x_m, real_t band_m);

/* 1 when the ZMP is valid and inside the band, else 0: an undefined ZMP is
 * not "inside", so a caller that needs "outside" must ask zmp_band. */
int zmp_in_band(const zmp_result_t *z, real_t support_ankle_x_m, real_t band_m);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_CORE_ZMP_H */
