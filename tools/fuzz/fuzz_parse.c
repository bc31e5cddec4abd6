/* libFuzzer harness of the parsers that scenario and fault files feed
 * (make fuzz, tests/test_fuzz.py), under ASan and UBSan:
 *
 *   byte 0 even: fault rules (fault_layer.c's fl_add_rule), each
 *                NUL-separated string one rule, then a few cycles of frames
 *                through the layer they built;
 *   byte 0 odd:  the controller's options (fw_options.c, the [controller]
 *                and [gait] sections' keys become these), pairs of strings
 *                name, value; then the node built from the result runs a
 *                few cycles.
 *
 * A parser must return (a rule or option taken, or refused with a
 * NUL-terminated reason), never crash, never leave a configuration the
 * node cannot run. */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "fault_layer.h"
#include "fw_app.h"
#include "fw_options.h"

#define MAX_INPUT 4096u
#define MAX_STRINGS 32u

/* Splits `text` (NUL-terminated) at its NULs into at most MAX_STRINGS strings. */
static size_t split(char *text, size_t len, char **out)
{
    size_t n = 0, start = 0;
    for (size_t i = 0; i <= len && n < MAX_STRINGS; ++i) {
        if (text[i] == '\0') {
            out[n++] = &text[start];
            start = i + 1;
        }
    }
    return n;
}

static void check_reason(const char *err, size_t cap)
{
    if (memchr(err, '\0', cap) == NULL) {
        abort();              /* a reason without its terminator */
    }
}

static void fuzz_rules(char **s, size_t n)
{
    static fl_layer_t fl;
    static fl_out_t out[FL_MAX_OUT];
    fl_init(&fl, 7);
    for (size_t i = 0; i < n; ++i) {
        char err[200];
        memset(err, 'x', sizeof(err));
        if (fl_add_rule(&fl, s[i], err, sizeof(err)) != 0) {
            check_reason(err, sizeof(err));
        }
    }
    /* The rules at work: SYNCs and every feedback ID, a few cycles. */
    static const uint32_t ids[] = { 0x181, 0x182, 0x191, 0x192, 0x1A0, 0x101, 0x102, 0x300 };
    for (uint32_t cycle = 0; cycle < 6; ++cycle) {
        bus_frame_t f;
        memset(&f, 0, sizeof(f));
        f.id = FL_SYNC_ID;
        f.len = 5;
        memcpy(&f.data[1], &cycle, sizeof(cycle));
        (void)fl_pass(&fl, FL_TO_PLANT, &f, out, FL_MAX_OUT);
        for (size_t k = 0; k < sizeof(ids) / sizeof(ids[0]); ++k) {
            f.id = ids[k];
            f.len = 8;
            f.data[1] = (uint8_t)cycle;
            (void)fl_pass(&fl, k < 5 ? FL_TO_NODE : FL_TO_PLANT, &f, out, FL_MAX_OUT);
        }
    }
    static char stats[8192];
    if (fl_format_stats(&fl, stats, sizeof(stats)) != 0) {
        abort();              /* 16 rules' counters always fit */
    }
}

static void fuzz_options(char **s, size_t n)
{
    static fw_app_t app;
    fw_config_t cfg;
    fw_config_default(&cfg);
    for (size_t i = 0; i + 1 < n; i += 2) {
        char err[160];
        memset(err, 'x', sizeof(err));
        if (fw_options_apply(&cfg, s[i], s[i + 1], err, sizeof(err)) < 0) {
            check_reason(err, sizeof(err));
        }
    }
    fw_app_init(&app, &cfg);
    for (int k = 0; k < 3; ++k) {
        bus_frame_t sync, tx[FW_APP_MAX_TX];
        fw_app_begin_cycle(&app, &sync);
        (void)fw_app_end_cycle(&app, tx, FW_APP_MAX_TX);
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1) {
        return 0;
    }
    /* A buffer of the input's own size, so that a parser reading past a
     * string's end is caught by ASan rather than reading stale bytes. */
    const size_t len = size - 1 < MAX_INPUT ? size - 1 : MAX_INPUT;
    char *text = malloc(len + 1);
    if (!text) {
        return 0;
    }
    memcpy(text, data + 1, len);
    text[len] = '\0';
    char *strings[MAX_STRINGS];
    const size_t n = split(text, len, strings);
    if (data[0] % 2u == 0) {
        fuzz_rules(strings, n);
    } else {
        fuzz_options(strings, n);
    }
    free(text);
    return 0;
}
