/* A flat C API over fw_app for the Python bindings (fwapp.py beside it): the
 * node logic and core tested from pytest with the same encoded frames the
 * bus carries, no bus needed (the crazyflie-firmware way). */
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "fault_layer.h"
#include "fw_app.h"
#include "fw_options.h"
#include "shim_abi.h"

#define SHIM_COUNTERS 11

static const shim_abi_t k_abi[] = {
    { "counters", SHIM_COUNTERS }, { "tx_frames", FW_APP_MAX_TX }, { "frame_len", BUS_FRAME_MAX_LEN },
    { "key", FW_KEY_LEN }, { "joints", ROBOT_NUM_JOINTS }, { "fw_cmd_layout", 3 },
};
SHIM_ABI(shim, k_abi)

size_t shim_app_size(void) { return sizeof(fw_app_t); }

void shim_init(void *app, int autostart)
{
    fw_config_t cfg;
    fw_config_default(&cfg);
    cfg.autostart = autostart;
    fw_app_init((fw_app_t *)app, &cfg);
}

/* As shim_init, then the controller options of the host ports
 * (fw_options.h) as name/value pairs; returns -1 on a bad one. */
int shim_init_args(void *app, int autostart, int n, const char **names, const char **values)
{
    fw_config_t cfg;
    fw_config_default(&cfg);
    cfg.autostart = autostart;
    for (int i = 0; i < n; ++i) {
        char err[160];
        if (fw_options_apply(&cfg, names[i], values[i], err, sizeof(err)) < 1) {
            return -1;
        }
    }
    fw_app_init((fw_app_t *)app, &cfg);
    return 0;
}

uint32_t shim_watchdog_cycles(void)
{
    fw_config_t cfg;
    fw_config_default(&cfg);
    return cfg.watchdog_cycles;
}

int shim_begin(void *app, uint32_t *id, uint8_t *data)
{
    bus_frame_t f;
    fw_app_begin_cycle((fw_app_t *)app, &f);
    *id = f.id;
    memcpy(data, f.data, f.len);
    return f.len;
}

void shim_rx(void *app, uint32_t id, uint8_t len, const uint8_t *data)
{
    bus_frame_t f;
    memset(&f, 0, sizeof(f));
    f.id = id;
    f.len = len > BUS_FRAME_MAX_LEN ? (uint8_t)BUS_FRAME_MAX_LEN : len;
    memcpy(f.data, data, f.len);
    fw_app_rx((fw_app_t *)app, &f);
}

/* ids[FW_APP_MAX_TX], lens[FW_APP_MAX_TX], data[FW_APP_MAX_TX * BUS_FRAME_MAX_LEN] */
int shim_end(void *app, uint32_t *ids, uint8_t *lens, uint8_t *data)
{
    bus_frame_t out[FW_APP_MAX_TX];
    const size_t n = fw_app_end_cycle((fw_app_t *)app, out, FW_APP_MAX_TX);
    for (size_t i = 0; i < n; ++i) {
        ids[i] = out[i].id;
        lens[i] = out[i].len;
        memcpy(&data[i * BUS_FRAME_MAX_LEN], out[i].data, out[i].len);
    }
    return (int)n;
}

int shim_complete(const void *app) { return fw_app_feedback_complete((const fw_app_t *)app); }
int shim_state(const void *app) { return (int)((const fw_app_t *)app)->state; }
unsigned shim_faults(const void *app) { return ((const fw_app_t *)app)->faults; }

/* rx_unknown, rx_bad_len, rx_bad_crc, rx_out_of_range, rx_stale, fb_missed, cmd_accepted,
 * cmd_forged, cmd_replayed, cmd_stale, cmd_mac_short */
void shim_counters(const void *app, uint16_t out[SHIM_COUNTERS])
{
    const fw_counters_t *c = &((const fw_app_t *)app)->counters;
    const uint16_t v[SHIM_COUNTERS] = { c->rx_unknown, c->rx_bad_len, c->rx_bad_crc, c->rx_out_of_range,
                             c->rx_stale, c->fb_missed, c->cmd_accepted, c->cmd_forged,
                             c->cmd_replayed, c->cmd_stale, c->cmd_mac_short };
    memcpy(out, v, sizeof(v));
}

void shim_set_key(void *app, const uint8_t key[FW_KEY_LEN]) { fw_app_set_key((fw_app_t *)app, key); }

/* The node's CMAC (protocol/cmac.c), for the known-answer and cross checks. */
void shim_cmac(const uint8_t key[CMAC_KEY_LEN], const uint8_t *msg, size_t len, uint8_t tag[CMAC_TAG_LEN])
{
    cmac_key_t k;
    cmac_init(&k, key);
    cmac_compute(&k, msg, len, tag);
}

/* The standing controller alone: q, qd [6], base pitch and rate, tau out [6]. */
void shim_stand(const float *q, const float *qd, float pitch, float pitch_rate, float *tau)
{
    stand_params_t p;
    stand_input_t in;
    joint_cmd_t out;
    stand_params_default(&p);
    memset(&in, 0, sizeof(in));
    for (int i = 0; i < ROBOT_NUM_JOINTS; ++i) {
        in.q_rad[i] = q[i];
        in.qd_rad_s[i] = qd[i];
    }
    in.base_pitch_rad = pitch;
    in.base_pitch_rate_rad_s = pitch_rate;
    (void)stand_params_clamp(&p);
    stand_ctrl_step(&p, &in, &out);
    memcpy(tau, out.tau_nm, sizeof(out.tau_nm));
}

/* The fault layer's rule parser (tools/hil/): 0 if `spec` is a rule,
 * else -1 with the reason in err. */
int shim_fault_rule(const char *spec, char *err, size_t err_len)
{
    static fl_layer_t fl;
    fl_init(&fl, 1);
    return fl_add_rule(&fl, spec, err, err_len);
}

/* FW_CMD's authenticated layout as the node sees it: MAC offset, MAC
 * length, bytes the MAC covers after the ID. */
void shim_fw_cmd_layout(unsigned out[3])
{
    out[0] = FW_CMD_MAC_OFFSET;
    out[1] = FW_CMD_MAC_LEN;
    out[2] = FW_CMD_AUTH_LEN;
}

/* Runs `cycles` lockstep cycles of the fault layer with the given rules (SYNC, then
 * the cycle's five feedback frames); delivered[k]: frame `id` of cycle k reached the
 * node (SYNC: the plant) in cycle k. Returns 0, or -1 if a rule is refused. */
int shim_fault_delivered(const char **rules, int n_rules, uint64_t seed, uint32_t cycles, uint32_t id,
                         uint8_t *delivered)
{
    static fl_layer_t fl;
    static fl_out_t out[FL_MAX_OUT];
    static const uint32_t ids[] = { 0x181, 0x182, 0x191, 0x192, 0x1A0 };
    char err[200];
    fl_init(&fl, seed);
    for (int i = 0; i < n_rules; ++i) {
        if (fl_add_rule(&fl, rules[i], err, sizeof(err)) != 0) {
            return -1;
        }
    }
    for (uint32_t k = 0; k < cycles; ++k) {
        bus_frame_t f;
        memset(&f, 0, sizeof(f));
        f.id = FL_SYNC_ID;
        f.len = 5;
        memcpy(&f.data[1], &k, sizeof(k));
        delivered[k] = 0;
        size_t n = fl_pass(&fl, FL_TO_PLANT, &f, out, FL_MAX_OUT);
        for (size_t j = 0; j < n; ++j) {
            if (id == FL_SYNC_ID && out[j].frame.id == FL_SYNC_ID && out[j].dir == FL_TO_PLANT) {
                delivered[k] = 1;
            }
        }
        for (size_t d = 0; d < sizeof(ids) / sizeof(ids[0]); ++d) {
            f.id = ids[d];
            f.len = 8;
            f.data[1] = (uint8_t)k;
            n = fl_pass(&fl, FL_TO_NODE, &f, out, FL_MAX_OUT);
            for (size_t j = 0; j < n; ++j) {
                if (out[j].frame.id == id && out[j].dir == FL_TO_NODE && out[j].frame.data[1] == (uint8_t)k) {
                    delivered[k] = 1;
                }
            }
        }
    }
    return 0;
}
