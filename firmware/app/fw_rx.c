/* Every frame the node receives: routed by ID, its length, CRC, signal
 * ranges and counter checked before anything is taken (docs/protocol.md,
 * "Frame rules"); FW_CMD authenticated first. */
#include "fw_app.h"
#include "fw_app_internal.h"

#include <string.h>

#include "biped.h"          /* generated from protocol/biped.dbc at build time */
#include "biped_limits.h"   /* ... and its [min|max] of every signal */
#include "e2e.h"
#include "fw_scale.h"       /* the signals' scaling in float: no double on the node's path */

/* Counter rule for device feedback: the frame of cycle k carries k & 0xFF.
 * A counter equal to the last accepted one is a repeat, any other mismatch
 * is out of sequence; both are stale for this cycle. */
static int accept_counter(fw_app_t *app, fw_device_t dev, uint8_t counter)
{
    fw_dev_slot_t *slot = &app->dev[dev];
    if (slot->fresh || counter != (uint8_t)(app->cycle & 0xFFu)) {
        fw_count(&app->counters.rx_stale);
        return 0;
    }
    slot->fresh = 1;
    slot->has_last = 1;
    slot->last_counter = counter;
    slot->missed_in_row = 0;
    return 1;
}

/* Each handler: length and CRC are checked by the caller; unpack, range-check
 * every signal, then the counter, and only then commit the values. The L/R
 * variants differ only in names, so one macro stamps both. */
#define DEFINE_LEG_FB_HANDLER(side, SIDE, leg)                                                        \
    static void rx_leg_fb_##side(fw_app_t *app, const bus_frame_t *f)                           \
    {                                                                                          \
        struct biped_leg_fb_##side##_t m;                                                      \
        biped_leg_fb_##side##_unpack(&m, f->data, f->len);                                     \
        if (!biped_leg_fb_##side##_q_hip_##side##_is_in_range(m.q_hip_##side) ||               \
            !biped_leg_fb_##side##_q_knee_##side##_is_in_range(m.q_knee_##side) ||             \
            !biped_leg_fb_##side##_q_ankle_##side##_is_in_range(m.q_ankle_##side) ||           \
            !biped_leg_fb_##side##_qd_hip_##side##_is_in_range(m.qd_hip_##side) ||             \
            !biped_leg_fb_##side##_qd_knee_##side##_is_in_range(m.qd_knee_##side) ||           \
            !biped_leg_fb_##side##_qd_ankle_##side##_is_in_range(m.qd_ankle_##side) ||         \
            !biped_leg_fb_##side##_tau_hip_##side##_is_in_range(m.tau_hip_##side) ||           \
            !biped_leg_fb_##side##_tau_knee_##side##_is_in_range(m.tau_knee_##side) ||         \
            !biped_leg_fb_##side##_tau_ankle_##side##_is_in_range(m.tau_ankle_##side)) {       \
            fw_count(&app->counters.rx_out_of_range);                                             \
            return;                                                                            \
        }                                                                                      \
        if (!accept_counter(app, FW_DEV_DRIVE_##SIDE, m.fb_##side##_counter)) {                 \
            return;                                                                            \
        }                                                                                      \
        real_t *q = &app->sensors.q_rad[LEG_##leg == LEG_LEFT ? 0 : ROBOT_LEG_JOINTS];         \
        real_t *qd = &app->sensors.qd_rad_s[LEG_##leg == LEG_LEFT ? 0 : ROBOT_LEG_JOINTS];     \
        q[JOINT_HIP] = FW_DECODE(LEG_FB_##SIDE##_Q_HIP_##SIDE, m.q_hip_##side);    \
        q[JOINT_KNEE] = FW_DECODE(LEG_FB_##SIDE##_Q_KNEE_##SIDE, m.q_knee_##side); \
        q[JOINT_ANKLE] = FW_DECODE(LEG_FB_##SIDE##_Q_ANKLE_##SIDE, m.q_ankle_##side); \
        qd[JOINT_HIP] = FW_DECODE(LEG_FB_##SIDE##_QD_HIP_##SIDE, m.qd_hip_##side); \
        qd[JOINT_KNEE] = FW_DECODE(LEG_FB_##SIDE##_QD_KNEE_##SIDE, m.qd_knee_##side); \
        qd[JOINT_ANKLE] = FW_DECODE(LEG_FB_##SIDE##_QD_ANKLE_##SIDE, m.qd_ankle_##side); \
    }

#define DEFINE_FOOT_FT_HANDLER(side, SIDE, leg)                                                      \
    static void rx_foot_ft_##side(fw_app_t *app, const bus_frame_t *f)                          \
    {                                                                                          \
        struct biped_foot_ft_##side##_t m;                                                     \
        biped_foot_ft_##side##_unpack(&m, f->data, f->len);                                    \
        if (!biped_foot_ft_##side##_fx_##side##_is_in_range(m.fx_##side) ||                    \
            !biped_foot_ft_##side##_fz_##side##_is_in_range(m.fz_##side) ||                    \
            !biped_foot_ft_##side##_my_##side##_is_in_range(m.my_##side)) {                    \
            fw_count(&app->counters.rx_out_of_range);                                             \
            return;                                                                            \
        }                                                                                      \
        if (!accept_counter(app, FW_DEV_FT_##SIDE, m.ft_##side##_counter)) {                    \
            return;                                                                            \
        }                                                                                      \
        app->sensors.foot_fx_n[LEG_##leg] = FW_DECODE(FOOT_FT_##SIDE##_FX_##SIDE, m.fx_##side); \
        app->sensors.foot_fz_n[LEG_##leg] = FW_DECODE(FOOT_FT_##SIDE##_FZ_##SIDE, m.fz_##side); \
        app->sensors.foot_my_nm[LEG_##leg] = FW_DECODE(FOOT_FT_##SIDE##_MY_##SIDE, m.my_##side); \
    }

DEFINE_LEG_FB_HANDLER(l, L, LEFT)
DEFINE_LEG_FB_HANDLER(r, R, RIGHT)
DEFINE_FOOT_FT_HANDLER(l, L, LEFT)
DEFINE_FOOT_FT_HANDLER(r, R, RIGHT)

static void rx_imu(fw_app_t *app, const bus_frame_t *f)
{
    struct biped_imu_data_t m;
    biped_imu_data_unpack(&m, f->data, f->len);
    if (!biped_imu_data_imu_pitch_is_in_range(m.imu_pitch) ||
        !biped_imu_data_imu_pitch_rate_is_in_range(m.imu_pitch_rate) ||
        !biped_imu_data_imu_ax_is_in_range(m.imu_ax) ||
        !biped_imu_data_imu_az_is_in_range(m.imu_az)) {
        fw_count(&app->counters.rx_out_of_range);
        return;
    }
    if (!accept_counter(app, FW_DEV_IMU, m.imu_counter)) {
        return;
    }
    app->sensors.base_pitch_rad = FW_DECODE(IMU_DATA_IMU_PITCH, m.imu_pitch);
    app->sensors.base_pitch_rate_rad_s = FW_DECODE(IMU_DATA_IMU_PITCH_RATE, m.imu_pitch_rate);
    app->imu_ax_m_s2 = FW_DECODE(IMU_DATA_IMU_AX, m.imu_ax);
    app->imu_az_m_s2 = FW_DECODE(IMU_DATA_IMU_AZ, m.imu_az);
}

void fw_app_set_key(fw_app_t *app, const uint8_t key[FW_KEY_LEN])
{
    cmac_init(&app->cmd_key, key);
    app->cmd_key_set = 1;
}

/* SecOC-style, FW_CMD and PARAM_SET alike: the MAC (ID, bytes 1 up to it)
 * first, so a forgery learns nothing; then one freshness for both, after the
 * last accepted (else a replay) and near this cycle (else stale). */
static int authentic_and_fresh(fw_app_t *app, const bus_frame_t *f, uint32_t freshness, size_t mac_offset)
{
    uint8_t msg[2u + FW_AUTH_MAX_LEN];
    const size_t covered = mac_offset - 1u;
    msg[0] = (uint8_t)(f->id & 0xFFu);
    msg[1] = (uint8_t)(f->id >> 8);
    memcpy(&msg[2], &f->data[1], covered);
    if (!app->cmd_key_set ||
        !cmac_verify(&app->cmd_key, msg, 2u + covered, &f->data[mac_offset], FW_CMD_MAC_LEN)) {
        fw_count(&app->counters.cmd_forged);
        return 0;
    }
    if (app->auth_has_last && freshness <= app->auth_last_freshness) {
        fw_count(&app->counters.cmd_replayed);
        return 0;
    }
    const uint64_t cycle = app->cycle;
    if ((uint64_t)freshness + FW_FRESH_PAST_CYCLES < cycle || freshness > cycle + FW_FRESH_AHEAD_CYCLES) {
        fw_count(&app->counters.cmd_stale);
        return 0;
    }
    return 1;
}

static void rx_fw_cmd(fw_app_t *app, const bus_frame_t *f)
{
    struct biped_fw_cmd_t m;
    biped_fw_cmd_unpack(&m, f->data, f->len);
    if (!authentic_and_fresh(app, f, m.fc_freshness, FW_CMD_MAC_OFFSET)) {
        return;
    }
    if (!biped_fw_cmd_fc_command_is_in_range(m.fc_command) ||
        !biped_fw_cmd_fc_comp_mode_is_in_range(m.fc_comp_mode) ||
        !biped_fw_cmd_fc_k_gain_is_in_range(m.fc_k_gain) ||
        !biped_fw_cmd_fc_boundary_is_in_range(m.fc_boundary)) {
        fw_count(&app->counters.rx_out_of_range);
        return;
    }
    /* The harness increments the counter per command: a repeat is a replay. */
    if (app->cmd_has_last && m.fc_counter == app->cmd_last_counter) {
        fw_count(&app->counters.rx_stale);
        return;
    }
    app->cmd_has_last = 1;
    app->cmd_last_counter = m.fc_counter;
    app->auth_has_last = 1;
    app->auth_last_freshness = m.fc_freshness;
    fw_count(&app->counters.cmd_accepted);

    /* The compensator's switch and parameters take effect in this cycle's
     * control step (fw_app_end_cycle runs after the frames of the cycle). */
    if (m.fc_comp_mode == BIPED_FW_CMD_FC_COMP_MODE_OFF_CHOICE) {
        app->params.comp.enabled = 0;
    } else if (m.fc_comp_mode == BIPED_FW_CMD_FC_COMP_MODE_ON_CHOICE) {
        app->params.comp.enabled = 1;
    }
    if (m.fc_params_valid) {
        app->params.comp.k_gain = qr_from_real(FW_DECODE(FW_CMD_FC_K_GAIN, m.fc_k_gain));
        app->params.comp.band_m = qr_from_real(FW_DECODE(FW_CMD_FC_BOUNDARY, m.fc_boundary));
        (void)zc_params_clamp(&app->params.comp);
    }

    fw_state_command(app, m.fc_command);
}

/* PARAM_GET: a row's value in force, to anyone. A read changes nothing, so
 * a copy is answered again; its counter is the asker's, not checked. */
static void rx_param_get(fw_app_t *app, const bus_frame_t *f)
{
    struct biped_param_get_t m;
    biped_param_get_unpack(&m, f->data, f->len);
    fw_state_param_reply(app, m.pg_index, BIPED_PARAM_VALUE_PV_STATUS_OK_CHOICE);
}

/* PARAM_SET: authenticated as FW_CMD is (its freshness, strictly rising,
 * is the replay guard: askers in other processes share no alive counter),
 * then the state machine's rule and the row's range; every refusal answered. */
static void rx_param_set(fw_app_t *app, const bus_frame_t *f)
{
    struct biped_param_set_t m;
    biped_param_set_unpack(&m, f->data, f->len);
    if (!authentic_and_fresh(app, f, m.ps_freshness, FW_PARAM_SET_MAC_OFFSET)) {
        fw_state_param_refused(app, m.ps_index, BIPED_PARAM_VALUE_PV_STATUS_UNAUTHENTIC_CHOICE);
        return;
    }
    app->auth_has_last = 1;
    app->auth_last_freshness = m.ps_freshness;
    if (!biped_param_set_ps_value_is_in_range(m.ps_value)) {
        fw_count(&app->counters.rx_out_of_range);
        fw_state_param_refused(app, m.ps_index, BIPED_PARAM_VALUE_PV_STATUS_OUT_OF_RANGE_CHOICE);
        return;
    }
    fw_state_param_set(app, m.ps_index, (real_t)m.ps_value);
}

typedef struct {
    uint32_t id;
    uint8_t len;
    void (*handle)(fw_app_t *app, const bus_frame_t *f);
} rx_route_t;

static const rx_route_t k_routes[] = {
    { BIPED_LEG_FB_L_FRAME_ID, BIPED_LEG_FB_L_LENGTH, rx_leg_fb_l },
    { BIPED_LEG_FB_R_FRAME_ID, BIPED_LEG_FB_R_LENGTH, rx_leg_fb_r },
    { BIPED_FOOT_FT_L_FRAME_ID, BIPED_FOOT_FT_L_LENGTH, rx_foot_ft_l },
    { BIPED_FOOT_FT_R_FRAME_ID, BIPED_FOOT_FT_R_LENGTH, rx_foot_ft_r },
    { BIPED_IMU_DATA_FRAME_ID, BIPED_IMU_DATA_LENGTH, rx_imu },
    { BIPED_FW_CMD_FRAME_ID, BIPED_FW_CMD_LENGTH, rx_fw_cmd },
    { BIPED_PARAM_GET_FRAME_ID, BIPED_PARAM_GET_LENGTH, rx_param_get },
    { BIPED_PARAM_SET_FRAME_ID, BIPED_PARAM_SET_LENGTH, rx_param_set },
};

void fw_app_rx(fw_app_t *app, const bus_frame_t *frame)
{
    for (size_t i = 0; i < sizeof(k_routes) / sizeof(k_routes[0]); ++i) {
        const rx_route_t *route = &k_routes[i];
        if (route->id != frame->id) {
            continue;
        }
        const int authenticated = frame->id == BIPED_FW_CMD_FRAME_ID || frame->id == BIPED_PARAM_SET_FRAME_ID;
        if (frame->len < route->len && authenticated) {
            /* A command without room for its whole MAC: an attack on the
             * authentication as much as a length error. */
            fw_count(&app->counters.cmd_mac_short);
        } else if (frame->len != route->len) {
            fw_count(&app->counters.rx_bad_len);
        } else if (!e2e_check(frame->id, frame->data, frame->len)) {
            fw_count(&app->counters.rx_bad_crc);
        } else {
            route->handle(app, frame);
        }
        return;
    }
    fw_count(&app->counters.rx_unknown);
}
