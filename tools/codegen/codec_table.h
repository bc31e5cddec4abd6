/* Frame-ID dispatch over the generated codec, for build/codec-check. */
#ifndef BIPED_TOOLS_CODEC_TABLE_H
#define BIPED_TOOLS_CODEC_TABLE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    uint32_t id;
    uint8_t len;
    uint8_t num_signals;   /* in DBC order */
    const char *name;
    int (*encode)(const double *values, uint8_t *out, size_t size);
    int (*decode)(const uint8_t *in, size_t len, double *values);
} codec_entry_t;

extern const codec_entry_t codec_table[];
extern const size_t codec_table_len;

#ifdef __cplusplus
}
#endif

#endif /* BIPED_TOOLS_CODEC_TABLE_H */
