/* N-step capturability of the linear inverted pendulum, beyond the paper
 * (docs/recovery.md, "Capturability"), after Koolen et al. (2012), for
 * capture-point stepping (step_adjust.h).
 *
 * The DCM's offset r (step_adjust: its error from the reference's, the
 * plan's own offset from the stance ankle) grows, over the time T to the
 * next landing with the CoP held at the sole's edge c, to c + (r - c)
 * exp(w T); a step of at most l then takes l off it, and each further
 * step takes T again. So r is capturable in N steps when
 *     r <= d_N,  d_0 = c,  d_N = c + (d_{N-1} + l - c) exp(-w T),
 * d_N growing with N to c + l / (exp(w T) - 1). cap_steps_needed names
 * the least such N for an offset, the side's c and l given.
 *
 * No parameters of its own: the caller's table gives c, l, w and T. Pure:
 * one exp per call.
 */
#ifndef BIPED_CORE_CAPTURE_H
#define BIPED_CORE_CAPTURE_H

#include "core_util.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The regions computed: d_0 .. d_CAP_STEPS_MAX. */
#define CAP_STEPS_MAX 4

typedef struct {
    real_t omega_rad_s;   /* w */
    real_t sole_m;        /* c: the CoP's reach from the ankle on the offset's side, >= 0 */
    real_t step_m;        /* l: a step's reach beyond the nominal one, >= 0 */
    real_t step_time_s;   /* T: the time to the next landing, then each step's */
} cap_input_t;

/* d_0 .. d_CAP_STEPS_MAX, each >= the one before. */
void cap_regions(const cap_input_t *in, real_t d_m[CAP_STEPS_MAX + 1]);
/* The least N with |offset| <= d_N; CAP_STEPS_MAX + 1 when none is. */
int cap_steps_needed(const cap_input_t *in, real_t offset_m);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_CORE_CAPTURE_H */
