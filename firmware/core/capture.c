#include "capture.h"

#include "core_util.h"

void cap_regions(const cap_input_t *in, real_t d_m[CAP_STEPS_MAX + 1])
{
    const real_t c = real_clamp(real_abs(real_sanitize(in->sole_m)), R(0.0f), R(1.0f));
    const real_t l = real_clamp(real_abs(real_sanitize(in->step_m)), R(0.0f), R(2.0f));
    const real_t wt = real_clamp(real_sanitize(in->omega_rad_s) * real_sanitize(in->step_time_s), R(0.0f), R(10.0f));
    const real_t shrink = R(1.0f) / cu_exp_pos(wt);      /* exp(-w T), the exp at least 1 */
    d_m[0] = c;
    for (int n = 1; n <= CAP_STEPS_MAX; ++n) {
        d_m[n] = c + (d_m[n - 1] + l - c) * shrink;
    }
}

int cap_steps_needed(const cap_input_t *in, real_t offset_m)
{
    real_t d[CAP_STEPS_MAX + 1];
    cap_regions(in, d);
    const real_t r = real_abs(real_sanitize(offset_m));
    for (int n = 0; n <= CAP_STEPS_MAX; ++n) {
        if (r <= d[n]) {
            return n;
        }
    }
    return CAP_STEPS_MAX + 1;
}
