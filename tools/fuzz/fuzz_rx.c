/* libFuzzer harness of the node's receive path (make fuzz; make test runs
 * a bounded number of executions): fw_app_rx with frames of every
 * identifier, any length and any payload, in any order, across control
 * cycles, under AddressSanitizer and UndefinedBehaviorSanitizer. A crash,
 * a sanitizer report or an out-of-range output is a failure.
 *
 * Input: one byte of configuration (bit 0: walk instead of stand), then
 * records [ctl, id_lo, id_hi, len, payload[len]]:
 *   ctl bit 0  end the cycle before this frame (end_cycle, begin_cycle)
 *   ctl bit 1  seal the frame with a valid E2E CRC, so that the decoders
 *              and the controllers behind the checks are reached too
 * id is 11 bits, len is taken modulo 65 (a CAN FD frame holds at most
 * 64 bytes; lengths that are not CAN FD lengths are the node's to refuse).
 * A recorded walk's frames make the seed corpus
 * (tools/fuzz/seed_corpus.py). */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "e2e.h"
#include "fw_app.h"

static fw_app_t g_app;

/* Every torque the node commands must be a finite number within its
 * frame's range: the decoders and controllers never let a frame's
 * content through as NaN or beyond the wire. */
static void check_outputs(const fw_frame_t *out, size_t n)
{
    for (size_t i = 0; i < n; ++i) {
        if (out[i].len > FW_FRAME_MAX_LEN) {
            abort();
        }
    }
    for (int k = 0; k < ROBOT_NUM_JOINTS; ++k) {
        const real_t t = g_app.tau_cmd.tau_nm[k];
        if (!(t == t) || fabsf(t) > R(100.0f)) {
            abort();
        }
    }
}

static void end_and_begin(void)
{
    fw_frame_t out[FW_APP_MAX_TX], sync;
    const size_t n = fw_app_end_cycle(&g_app, out, FW_APP_MAX_TX);
    check_outputs(out, n);
    fw_app_begin_cycle(&g_app, &sync);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fw_config_t cfg;
    fw_config_default(&cfg);
    if (size > 0 && (data[0] & 1u)) {
        cfg.start_state = FW_STATE_WALK;
        cfg.walk_settle_cycles = 2u;       /* walk within the input's few cycles */
    }
    fw_app_init(&g_app, &cfg);
    fw_frame_t sync;
    fw_app_begin_cycle(&g_app, &sync);
    size_t i = 1;
    while (i + 4 <= size) {
        const uint8_t ctl = data[i];
        fw_frame_t f;
        memset(&f, 0, sizeof(f));
        f.id = (uint32_t)data[i + 1] | ((uint32_t)(data[i + 2] & 0x07u) << 8);
        f.len = (uint8_t)(data[i + 3] % (FW_FRAME_MAX_LEN + 1u));
        i += 4;
        const size_t avail = size - i < f.len ? size - i : f.len;
        memcpy(f.data, data + i, avail);
        i += avail;
        if (ctl & 1u) {
            end_and_begin();
        }
        if ((ctl & 2u) && f.len > 0) {
            e2e_seal(f.id, f.data, f.len);
        }
        fw_app_rx(&g_app, &f);
    }
    end_and_begin();
    return 0;
}
