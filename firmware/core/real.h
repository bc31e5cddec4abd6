/* Scalar type of the pure control core.
 *
 * The core is written against real_t so that a Q16.16 build can replace the
 * float one: every quantity has a bounded range (documented at its
 * definition), divisions are guarded, and transcendental functions go
 * through these wrappers so a fixed-point build can swap in tables.
 * The float build is what runs today; it must not promote to double
 * (-Wdouble-promotion), because a Cortex-M4F has a single-precision FPU only.
 */
#ifndef BIPED_CORE_REAL_H
#define BIPED_CORE_REAL_H

#include <math.h>

#include "trig.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef float real_t;

#define R(x) ((real_t)(x))

/* The core's own sine and cosine (trig.h), not libm's: the same bits on
 * every CPU. fabsf and sqrtf are exact in IEEE-754 everywhere. */
static inline real_t real_sin(real_t x) { return trig_sin(x); }
static inline real_t real_cos(real_t x) { return trig_cos(x); }
static inline real_t real_abs(real_t x) { return fabsf(x); }
/* No guard: every caller (gait, walk_ctrl) passes x >= 0 itself, via a
 * ratio of clamped positives, a tested square or real_abs. */
static inline real_t real_sqrt(real_t x) { return sqrtf(x); }

static inline real_t real_clamp(real_t x, real_t lo, real_t hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

/* NaN compares false with everything, so a NaN input would slip through a
 * plain clamp: map it to zero first (the safe torque of a drive). */
static inline real_t real_sanitize(real_t x)
{
    return (x == x) ? x : R(0.0f);
}

#ifdef __cplusplus
}
#endif

#endif /* BIPED_CORE_REAL_H */
