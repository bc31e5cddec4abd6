/* The scalar of the stages that also build in fixed point: the ZMP
 * compensator (zmp_comp) and the touchdown impedance law (foot_imp).
 *
 * qr_t is real_t (float) by default. With -DREAL_Q16 (make REAL=q16,
 * make firmware REAL=q16) it is Q16.16: int32 with 16 fraction bits,
 * range +-32768, resolution 1.5e-5. Those stages compute only through
 * the functions below, so one source gives both builds, and the float
 * build's arithmetic is exactly the plain expressions it replaced.
 *
 * In Q16.16 every operation rounds to nearest and saturates instead of
 * wrapping (int64 intermediates), and a division by zero saturates
 * towards the numerator's sign. The control period and times inside the
 * compensator's return (qr_dt_t) are Q1.31 instead: 1 ms in Q16.16 would
 * be 66 LSB, a 0.7 % error in every integration step.
 *
 * The rest of the core stays float; the stages' callers convert at their
 * boundary (qr_from_real, qr_to_real), which in the float build is the
 * identity. docs/fixed_point.md has the range audit.
 */
#ifndef BIPED_CORE_QREAL_H
#define BIPED_CORE_QREAL_H

#include <stdint.h>

#include "real.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifdef REAL_Q16

typedef int32_t qr_t;
typedef int32_t qr_dt_t;              /* Q1.31 seconds, [0, 1) */

#define QR_FRAC 16
#define QR_MAX INT32_MAX
#define QR_MIN (-INT32_MAX)            /* symmetric: negation never overflows */
/* A constant: x is a float literal, folded at compile time. */
#define QR(x) ((qr_t)((x) < 0.0f ? (x) * 65536.0f - 0.5f : (x) * 65536.0f + 0.5f))
#define QR_DT(x) ((qr_dt_t)((x) * 2147483648.0f + 0.5f))

static inline qr_t qr_sat(int64_t v)
{
    return v > QR_MAX ? QR_MAX : (v < QR_MIN ? QR_MIN : (qr_t)v);
}

/* Round to nearest, halves away from zero, of v / 2^shift. */
static inline int64_t qr_round_shift(int64_t v, int shift)
{
    const int64_t half = (int64_t)1 << (shift - 1);
    return v >= 0 ? (v + half) >> shift : -((-v + half) >> shift);
}

static inline qr_t qr_add(qr_t a, qr_t b) { return qr_sat((int64_t)a + b); }
static inline qr_t qr_sub(qr_t a, qr_t b) { return qr_sat((int64_t)a - b); }
static inline qr_t qr_neg(qr_t a) { return -a; }
/* a b rounded to nearest, saturated; out of line for the MCU image's flash. */
qr_t qr_mul(qr_t a, qr_t b);

/* n / d rounded to nearest, halves away from zero (d != 0). */
int64_t qr_div_round(int64_t n, int64_t d);

static inline qr_t qr_div(qr_t a, qr_t b)
{
    if (b == 0) {
        return a >= 0 ? QR_MAX : QR_MIN;
    }
    return qr_sat(qr_div_round((int64_t)a * ((int64_t)1 << QR_FRAC), b));
}

/* sqrt(a) for a >= 0 (0 otherwise): the integer root of a * 2^16. */
qr_t qr_sqrt(qr_t a);

/* x times, or over, the control period. */
static inline qr_t qr_mul_dt(qr_t x, qr_dt_t dt) { return qr_sat(qr_round_shift((int64_t)x * dt, 31)); }
static inline qr_t qr_div_dt(qr_t x, qr_dt_t dt)
{
    return dt <= 0 ? (x >= 0 ? QR_MAX : QR_MIN) : qr_sat(qr_div_round((int64_t)x * ((int64_t)1 << 31), dt));
}
static inline qr_dt_t qr_dt_add(qr_dt_t t, qr_dt_t dt)
{
    const int64_t s = (int64_t)t + dt;
    return s > INT32_MAX ? INT32_MAX : (qr_dt_t)s;
}
static inline qr_t qr_from_dt(qr_dt_t t) { return (qr_t)qr_round_shift(t, 31 - QR_FRAC); }

/* x rounded to nearest, saturated; NaN: 0. Out of line, as qr_mul and the
 * two above: inlined at every call they cost the MCU image flash. */
qr_t qr_from_real(real_t x);
static inline real_t qr_to_real(qr_t x) { return (real_t)x * R(1.0f / 65536.0f); }
static inline qr_dt_t qr_dt_from_real(real_t x)
{
    /* [0, 0.999] s (NaN: 0), rounded to nearest; from 2^23 on the
     * product is an integer already. */
    const real_t s = real_clamp(real_sanitize(x), R(0.0f), R(0.999f)) * R(2147483648.0f);
    return (qr_dt_t)(s < R(8388608.0f) ? s + R(0.5f) : s);
}
static inline real_t qr_dt_to_real(qr_dt_t t) { return (real_t)t * R(1.0f / 2147483648.0f); }
static inline qr_t qr_abs(qr_t x) { return x < 0 ? -x : x; }
static inline qr_t qr_sanitize(qr_t x) { return x; }   /* an integer is never NaN */

#else

typedef real_t qr_t;
typedef real_t qr_dt_t;

#define QR(x) R(x)
#define QR_DT(x) R(x)

static inline qr_t qr_add(qr_t a, qr_t b) { return a + b; }
static inline qr_t qr_sub(qr_t a, qr_t b) { return a - b; }
static inline qr_t qr_neg(qr_t a) { return -a; }
static inline qr_t qr_mul(qr_t a, qr_t b) { return a * b; }
static inline qr_t qr_div(qr_t a, qr_t b) { return a / b; }
static inline qr_t qr_sqrt(qr_t a) { return real_sqrt(a); }
static inline qr_t qr_mul_dt(qr_t x, qr_dt_t dt) { return x * dt; }
static inline qr_t qr_div_dt(qr_t x, qr_dt_t dt) { return x / dt; }
static inline qr_dt_t qr_dt_add(qr_dt_t t, qr_dt_t dt) { return t + dt; }
static inline qr_t qr_from_dt(qr_dt_t t) { return t; }
static inline qr_t qr_from_real(real_t x) { return x; }
static inline real_t qr_to_real(qr_t x) { return x; }
static inline qr_dt_t qr_dt_from_real(real_t x) { return x; }
static inline real_t qr_dt_to_real(qr_dt_t t) { return t; }
static inline qr_t qr_abs(qr_t x) { return real_abs(x); }
static inline qr_t qr_sanitize(qr_t x) { return real_sanitize(x); }

#endif

/* The same in both builds: comparisons order Q16.16 as they order float. */
static inline qr_t qr_clamp(qr_t x, qr_t lo, qr_t hi) { return x < lo ? lo : (x > hi ? hi : x); }

#ifdef __cplusplus
}
#endif

#endif /* BIPED_CORE_QREAL_H */
