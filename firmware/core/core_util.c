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
