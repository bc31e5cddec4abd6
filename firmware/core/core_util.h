/* What every core module shares: the control period, the other leg, the
 * NaN test, the clamp that reports it clamped, and the loop that holds a
 * parameter struct to its table's ranges (prefix cu_).
 *
 * The period is the SYNC's cycle time in protocol/biped.dbc; the core
 * includes no protocol header, so it carries the figure here, and
 * tests/test_code_shape.py holds the two equal. Each module's dt_s
 * parameter defaults to it; the node sets them all from one value.
 */
#ifndef BIPED_CORE_CORE_UTIL_H
#define BIPED_CORE_CORE_UTIL_H

#include <stddef.h>

#include "real.h"
#include "robot_model.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A float literal, so that R() and the Q16.16 QR_DT() both take it. */
#define CU_PERIOD_S 0.001f

static inline int cu_other_leg(int leg)
{
    return leg == LEG_LEFT ? LEG_RIGHT : LEG_LEFT;
}

/* NaN is the one value unequal to itself. */
static inline int cu_is_nan(real_t x)
{
    return x != x;
}

/* x within [lo, hi], NaN read as 0; *flags gets bit when that changed x. */
static inline real_t cu_clamp_flag(real_t x, real_t lo, real_t hi, unsigned *flags, unsigned bit)
{
    const real_t c = real_clamp(real_sanitize(x), lo, hi);
    if (c != x) {
        *flags |= bit;
    }
    return c;
}

/* The same for an int; *flags gets 1. */
static inline int cu_clamp_int(int x, int lo, int hi, unsigned *flags)
{
    const int c = x < lo ? lo : (x > hi ? hi : x);
    if (c != x) {
        *flags |= 1u;
    }
    return c;
}

/* A parameter table's range rows, built from the table with offsetof: one
 * loop clamps every field, where an unrolled clamp per field would cost
 * the MCU's flash several times over. */
typedef struct {
    unsigned short offset;
    real_t lo, hi;
} cu_real_range_t;

typedef struct {
    unsigned short offset;
    int lo, hi;
} cu_int_range_t;

#define CU_COUNT(array) ((int)(sizeof(array) / sizeof((array)[0])))

/* exp(x) for 0 <= x <= CU_EXP_ARG_MAX (x clamped there): no logarithm, no
 * library; CU_EXP_MAX is its ceiling, exp(CU_EXP_ARG_MAX). */
#define CU_EXP_ARG_MAX 10.0f
#define CU_EXP_MAX R(22026.465f)
real_t cu_exp_pos(real_t x);

/* Every listed field of *params held within its range (NaN read as 0);
 * returns flag when any field changed, else 0. */
unsigned cu_clamp_ranges(void *params, const cu_real_range_t *reals, int n_reals, const cu_int_range_t *ints,
                         int n_ints, unsigned flag);

/* A table's R(field, default, unit, lo, hi, why), I(...) and derived
 * D(field, unit, lo, hi, why) rows as defaults (into a local p) and as range
 * rows (of CU_PARAMS_T, defined around the use); CU_NO_* drops a kind. */
#define CU_DEFAULT_R(field, def, unit, lo, hi, why) p->field = R(def);
#define CU_DEFAULT_I(field, def, unit, lo, hi, why) p->field = (def);
#define CU_RANGE_R(field, def, unit, lo, hi, why) {offsetof(CU_PARAMS_T, field), R(lo), R(hi)},
#define CU_RANGE_I(field, def, unit, lo, hi, why) {offsetof(CU_PARAMS_T, field), lo, hi},
#define CU_RANGE_D(field, unit, lo, hi, why) {offsetof(CU_PARAMS_T, field), R(lo), R(hi)},
#define CU_NO_ROW(field, def, unit, lo, hi, why)
#define CU_NO_DERIVED(field, unit, lo, hi, why)

#ifdef __cplusplus
}
#endif

#endif /* BIPED_CORE_CORE_UTIL_H */
