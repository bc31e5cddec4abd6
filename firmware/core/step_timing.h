/* Step timing adaptation, beyond the paper (docs/recovery.md, "Step
 * timing"): the landing time chosen with the landing place, after Khadiv
 * et al. (2016), for capture-point stepping (step_adjust.h).
 *
 * Until the swing lands, T from now, the stance CoP sits at its edge c, so
 * the DCM error grows to e(T) = c + (|e| - c) exp(w T) (|e| > c), and
 * capturing it takes a landing offset of gain e(T) beyond the deadband.
 * The landing offsets reachable by then lie within foot_m +- move_m_s T
 * (step_adjust: from the lift-off point at the swing's average speed over
 * its re-timed whole), within the legs' reach, and T lies in [soonest_s, latest_s] (step_adjust's
 * clock rates). For each T the offset minimises Khadiv's cost
 *     J = w_offset r^2 + w_step d^2 + w_time (T - T_nom)^2
 * (d the offset, r what it leaves uncaptured) in closed form; the speed
 * limit makes the reachable set non-convex in exp(w T), so st_plan
 * tries the plan's own T_nom, then an even grid, and keeps the least J.
 *
 * Parameters: ST_PARAM_TABLE below, their one home, held by step_adjust
 * (sa_params_t.st). Pure: three exps per call, the grid's others by products.
 */
#ifndef BIPED_CORE_STEP_TIMING_H
#define BIPED_CORE_STEP_TIMING_H

#include "core_util.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The parameter table (field, default, unit, range, reason), the one home of
 * each number. R: a real, I: an int. */
#define ST_PARAM_TABLE(R, I)                                                                                          \
    I(candidates, 12, "", 2, 32, "landing times tried from the soonest to the latest: the grid's cost is per cycle")  \
    R(w_time, 1.0f, "1/s2", 0.0f, 1e4f, "Khadiv's weight of the landing time's change from the plan")                \
    R(w_step, 0.1f, "1/m2", 0.0f, 1e4f, "... of the landing's move from its nominal foothold")                       \
    R(w_offset, 100.0f, "1/m2", 1e-3f, 1e4f, "... of the DCM error the landing leaves: it dominates")

typedef struct {
    int candidates;       /* landing times on the grid */
    real_t w_time;        /* Khadiv's alpha for the time */
    real_t w_step;        /* ... the step */
    real_t w_offset;      /* ... the DCM offset left at the landing */
} st_params_t;

typedef struct {
    real_t err_m;                 /* e: the DCM error now, from the reference's */
    real_t sole_m;                /* c: the CoP's reach on the error's side, >= 0 */
    real_t omega_rad_s;           /* w */
    real_t gain;                  /* the landing offset per predicted error, on the error's side */
    real_t deadband_m;            /* none below it, all from twice it */
    real_t planned_s;             /* T_nom: the plan's landing, from now */
    real_t soonest_s, latest_s;   /* the landings the swing's clock allows, from now */
    real_t foot_m;                /* where the reachable landing offsets centre */
    real_t move_m_s;              /* ... and how fast they widen with T */
    real_t offset_lo_m, offset_hi_m;  /* its range: the legs' reach */
} st_input_t;

typedef struct {
    real_t land_s;                /* the chosen landing, from now */
    real_t offset_m;              /* its landing offset */
    real_t uncaptured_m;          /* r: the offset that would capture, less the one chosen */
    real_t cost;                  /* J there */
} st_out_t;

void st_params_default(st_params_t *p);
/* Each field of the table within its range (NaN read as 0); returns 1 if
 * one was clamped. */
unsigned st_params_clamp(st_params_t *p);
/* The predicted DCM error after t_s with the stance CoP at the edge c. */
real_t st_predicted_error(real_t err_m, real_t sole_m, real_t omega_rad_s, real_t t_s);
/* p as st_params_clamp leaves it (the caller clamps once). */
void st_plan(const st_params_t *p, const st_input_t *in, st_out_t *out);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_CORE_STEP_TIMING_H */
