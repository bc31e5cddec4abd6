#include "core_util.h"

unsigned cu_clamp_ranges(void *params, const cu_real_range_t *reals, int n_reals, const cu_int_range_t *ints,
                         int n_ints, unsigned flag)
{
    unsigned char *base = (unsigned char *)params;
    unsigned flags = 0u;
    for (int i = 0; i < n_reals; ++i) {
        real_t *field = (real_t *)(void *)(base + reals[i].offset);
        *field = cu_clamp_flag(*field, reals[i].lo, reals[i].hi, &flags, flag);
    }
    for (int i = 0; i < n_ints; ++i) {
        int *field = (int *)(void *)(base + ints[i].offset);
        unsigned changed = 0u;
        *field = cu_clamp_int(*field, ints[i].lo, ints[i].hi, &changed);
        flags |= changed ? flag : 0u;
    }
    return flags;
}

/* exp(x): halve until x <= 1/2, the series to its x^6 term, square back;
 * the squarings multiply the series' truncation, a small error against
 * the pendulum's own. */
real_t cu_exp_pos(real_t x)
{
    x = real_clamp(real_sanitize(x), R(0.0f), R(CU_EXP_ARG_MAX));
    int halvings = 0;
    while (x > R(0.5f) && halvings < 8) {
        x *= R(0.5f);
        ++halvings;
    }
    real_t e = R(1.0f) + x * (R(1.0f) + x * (R(0.5f) + x * (R(1.0f / 6.0f) +
               x * (R(1.0f / 24.0f) + x * (R(1.0f / 120.0f) + x * R(1.0f / 720.0f))))));
    for (int k = 0; k < halvings; ++k) {
        e *= e;
    }
    return e;
}
