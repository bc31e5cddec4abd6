/* A signal's physical value and its raw integer on the wire, in single
 * precision, from the DBC's factor, offset and range (generated into
 * biped_limits.h as *_SCALE_F, *_OFFSET_F, *_MIN_F, *_MAX_F).
 *
 * Why not the generated codec's _encode/_decode: they take and return
 * double, and a Cortex-M4F does double in software (round() included),
 * a large share of the cycle (make bench counts it). The
 * node keeps the generated pack/unpack and range checks (integers only)
 * and scales here; the scaling is the DBC's, so a factor changed there
 * changes the node at the next build. The two CPUs round float the same,
 * so the host and the board still send the same bytes.
 */
#ifndef BIPED_APP_FW_SCALE_H
#define BIPED_APP_FW_SCALE_H

#include <stdint.h>

#include "biped_limits.h"
#include "real.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Round half away from zero, as cantools' round(). The value is inside
 * the signal's range, whose raw integers are far below 2^23, so adding a
 * half is exact enough to round right. */
static inline int32_t fw_scale_encode(real_t v, real_t scale, real_t offset, real_t lo, real_t hi)
{
    const real_t x = (real_clamp(real_sanitize(v), lo, hi) - offset) / scale;
    return (int32_t)(x >= R(0.0f) ? x + R(0.5f) : x - R(0.5f));
}

/* SIG is the generated limits' key, e.g. LEG_FB_L_Q_HIP_L. */
#define FW_DECODE(SIG, raw) ((real_t)(raw) * BIPED_##SIG##_SCALE_F + BIPED_##SIG##_OFFSET_F)
#define FW_ENCODE(SIG, v)                                                                       \
    fw_scale_encode((v), BIPED_##SIG##_SCALE_F, BIPED_##SIG##_OFFSET_F, BIPED_##SIG##_MIN_F, \
                    BIPED_##SIG##_MAX_F)

#ifdef __cplusplus
}
#endif

#endif /* BIPED_APP_FW_SCALE_H */
