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
 *   ctl bit 2  a FW_CMD of full length: sign it with the node's key first
 *              (the MAC, and the freshness the node's cycle), so that the
 *              command handling behind the authentication is reached too
 * id is 11 bits, len is taken modulo 65 (a CAN FD frame holds at most
 * 64 bytes; lengths that are not CAN FD lengths are the node's to refuse).
 * A recorded walk's frames make the seed corpus
 * (tools/fuzz/seed_corpus.py). */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "biped.h"
#include "cmac.h"
#include "e2e.h"
#include "fw_app.h"

static fw_app_t g_app;
static const uint8_t k_key[FW_KEY_LEN] = { 0x10, 0x11, 0x12, 0x13, 0x14, 0x15, 0x16, 0x17,
                                           0x18, 0x19, 0x1A, 0x1B, 0x1C, 0x1D, 0x1E, 0x1F };

/* FW_CMD as an authentic sender makes it: freshness, then the MAC over
 * the ID and bytes 1..10 (docs/protocol.md). */
/* FW_CMD or PARAM_SET signed with the node's key, stamped with its cycle:
 * the fuzzer reaches what lies behind the authentication. */
static void sign_cmd(bus_frame_t *f)
{
    static cmac_key_t key;
    static int ready;
    if (!ready) {
        cmac_init(&key, k_key);
        ready = 1;
    }
    const int set = f->id == BIPED_PARAM_SET_FRAME_ID;
    const size_t mac_at = set ? FW_PARAM_SET_MAC_OFFSET : FW_CMD_MAC_OFFSET;
    const uint32_t fresh = g_app.cycle;
    memcpy(&f->data[set ? 8 : 7], &fresh, sizeof(fresh));
    uint8_t msg[2u + FW_AUTH_MAX_LEN], tag[CMAC_TAG_LEN];
    msg[0] = (uint8_t)(f->id & 0xFFu);
    msg[1] = (uint8_t)(f->id >> 8);
    memcpy(&msg[2], &f->data[1], mac_at - 1u);
    cmac_compute(&key, msg, 2u + mac_at - 1u, tag);
    memcpy(&f->data[mac_at], tag, FW_CMD_MAC_LEN);
}

/* Every torque the node commands must be a finite number within its
 * frame's range: the decoders and controllers never let a frame's
 * content through as NaN or beyond the wire. */
static void check_outputs(const bus_frame_t *out, size_t n)
{
    for (size_t i = 0; i < n; ++i) {
        if (out[i].len > BUS_FRAME_MAX_LEN) {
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
    bus_frame_t out[FW_APP_MAX_TX], sync;
    const size_t n = fw_app_end_cycle(&g_app, out, FW_APP_MAX_TX);
    check_outputs(out, n);
    fw_app_begin_cycle(&g_app, &sync);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fw_config_t cfg;
    fw_config_default(&cfg);
    if (size > 0 && (data[0] & 1u)) {
        cfg.walk_at_start = 1;
        cfg.walk_settle_cycles = 2u;       /* walk within the input's few cycles */
    }
    fw_app_init(&g_app, &cfg);
    fw_app_set_key(&g_app, k_key);
    bus_frame_t sync;
    fw_app_begin_cycle(&g_app, &sync);
    size_t i = 1;
    while (i + 4 <= size) {
        const uint8_t ctl = data[i];
        bus_frame_t f;
        memset(&f, 0, sizeof(f));
        f.id = (uint32_t)data[i + 1] | ((uint32_t)(data[i + 2] & 0x07u) << 8);
        f.len = (uint8_t)(data[i + 3] % (BUS_FRAME_MAX_LEN + 1u));
        i += 4;
        const size_t avail = size - i < f.len ? size - i : f.len;
        memcpy(f.data, data + i, avail);
        i += avail;
        if (ctl & 1u) {
            end_and_begin();
        }
        if ((ctl & 4u) && ((f.id == BIPED_FW_CMD_FRAME_ID && f.len == BIPED_FW_CMD_LENGTH) ||
                           (f.id == BIPED_PARAM_SET_FRAME_ID && f.len == BIPED_PARAM_SET_LENGTH))) {
            sign_cmd(&f);
        }
        if ((ctl & 2u) && f.len > 0) {
            e2e_seal(f.id, f.data, f.len);
        }
        fw_app_rx(&g_app, &f);
    }
    end_and_begin();
    return 0;
}
