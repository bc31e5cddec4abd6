#include "fw_app.h"

#include <stdio.h>
#include <string.h>

#include "biped.h"          /* generated from protocol/biped.dbc at build time */
#include "biped_limits.h"   /* ... and its [min|max] of every signal */
#include "core_util.h"
#include "e2e.h"
#include "fw_scale.h"       /* the signals' scaling in float: no double on the node's path */

void fw_config_default(fw_config_t *cfg)
{
    {
        fw_config_t *const p = cfg;   /* the name the table's default rows write through */
        FW_CONFIG_TABLE(CU_DEFAULT_R, CU_DEFAULT_I)
    }
    cfg->autostart = 1;
    cfg->start_state = FW_STATE_STAND;
    cfg->dt_s = R(CU_PERIOD_S);
    stand_params_default(&cfg->stand);
    gait_params_default(&cfg->gait);
    gait_contact_default(&cfg->contact);
    walk_params_default(&cfg->walk);
    sa_params_default(&cfg->step_adjust);
    est_params_default(&cfg->est);
#define FW_SETTING_R(field, value, unit, why) cfg->field = R(value);
#define FW_SETTING_I(field, value, unit, why) cfg->field = (value);
    FW_CORE_SETTINGS(FW_SETTING_R, FW_SETTING_I)
#undef FW_SETTING_R
#undef FW_SETTING_I
    cfg->est.dt_s = cfg->dt_s;
    zmp_params_default(&cfg->zmp, &cfg->walk.model);
    zc_params_default(&cfg->comp, &cfg->walk.model);
    cfg->comp.band_m = qr_from_real(cfg->zmp_band_m);
    cfg->comp.dt_s = qr_dt_from_real(cfg->dt_s);
    fw_config_apply_foot(cfg);
}

void fw_config_apply_foot(fw_config_t *cfg)
{
    const fw_foot_t f = cfg->foot;
    robot_model_set_sole(&cfg->walk.model, f.heel_m, f.toe_m);
    robot_model_set_sole(&cfg->stand.model, f.heel_m, f.toe_m);
    robot_model_set_sole(&cfg->est.model, f.heel_m, f.toe_m);
    cfg->zmp.sole_heel_m = f.heel_m;
    cfg->zmp.sole_toe_m = f.toe_m;
    cfg->comp.boundary_m = qr_from_real(f.boundary_m);
}

#define CU_PARAMS_T fw_config_t
static const cu_real_range_t fw_real_ranges[] = {FW_CONFIG_TABLE(CU_RANGE_R, CU_NO_ROW)};
#undef CU_PARAMS_T

static uint32_t clamp_u32(uint32_t x, uint32_t lo, uint32_t hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

/* The node's settings within their table's ranges. */
static void fw_config_clamp(fw_config_t *cfg)
{
    (void)cu_clamp_ranges(cfg, fw_real_ranges, CU_COUNT(fw_real_ranges), NULL, 0, 1u);
#define FW_CLAMP_U(field, def, unit, lo, hi, why) cfg->field = clamp_u32(cfg->field, lo, hi);
    FW_CONFIG_TABLE(CU_NO_ROW, FW_CLAMP_U)
#undef FW_CLAMP_U
}

void fw_app_init(fw_app_t *app, const fw_config_t *cfg)
{
    memset(app, 0, sizeof(*app));
    app->cfg = *cfg;
    /* The last guard: the tables' ranges (the options that set them refuse
     * a value outside first, with a message). */
    fw_config_clamp(&app->cfg);
    (void)walk_params_clamp(&app->cfg.walk);
    app->state = FW_STATE_STANDBY;
    app->support_leg = -1;
    if (cfg->autostart) {
        app->state = FW_STATE_STAND;
        /* Walking starts once the estimator has its first feedback. */
        app->walk_pending = cfg->start_state == FW_STATE_WALK;
    }
}

void fw_app_begin_cycle(fw_app_t *app, fw_frame_t *sync_out)
{
    struct biped_sync_t sync;
    for (int d = 0; d < FW_DEV_COUNT; ++d) {
        app->dev[d].fresh = 0;
    }
    biped_sync_init(&sync);
    sync.sync_cycle = app->cycle;
    memset(sync_out, 0, sizeof(*sync_out));
    sync_out->id = BIPED_SYNC_FRAME_ID;
    sync_out->len = (uint8_t)biped_sync_pack(sync_out->data, &sync, sizeof(sync_out->data));
    e2e_seal(sync_out->id, sync_out->data, sync_out->len);
}

static void count(uint16_t *counter)
{
    if (*counter < UINT16_MAX) {
        ++*counter;
    }
}

/* Counter rule for device feedback: the frame of cycle k carries k & 0xFF.
 * A counter equal to the last accepted one is a repeat, any other mismatch
 * is out of sequence; both are stale for this cycle. */
static int accept_counter(fw_app_t *app, fw_device_t dev, uint8_t counter)
{
    fw_dev_slot_t *slot = &app->dev[dev];
    if (slot->fresh || counter != (uint8_t)(app->cycle & 0xFFu)) {
        count(&app->counters.rx_stale);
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
    static void rx_leg_fb_##side(fw_app_t *app, const fw_frame_t *f)                           \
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
            count(&app->counters.rx_out_of_range);                                             \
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
    static void rx_foot_ft_##side(fw_app_t *app, const fw_frame_t *f)                          \
    {                                                                                          \
        struct biped_foot_ft_##side##_t m;                                                     \
        biped_foot_ft_##side##_unpack(&m, f->data, f->len);                                    \
        if (!biped_foot_ft_##side##_fx_##side##_is_in_range(m.fx_##side) ||                    \
            !biped_foot_ft_##side##_fz_##side##_is_in_range(m.fz_##side) ||                    \
            !biped_foot_ft_##side##_my_##side##_is_in_range(m.my_##side)) {                    \
            count(&app->counters.rx_out_of_range);                                             \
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

static void rx_imu(fw_app_t *app, const fw_frame_t *f)
{
    struct biped_imu_data_t m;
    biped_imu_data_unpack(&m, f->data, f->len);
    if (!biped_imu_data_imu_pitch_is_in_range(m.imu_pitch) ||
        !biped_imu_data_imu_pitch_rate_is_in_range(m.imu_pitch_rate) ||
        !biped_imu_data_imu_ax_is_in_range(m.imu_ax) ||
        !biped_imu_data_imu_az_is_in_range(m.imu_az)) {
        count(&app->counters.rx_out_of_range);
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

static void enter_safe(fw_app_t *app, uint16_t fault)
{
    app->state = FW_STATE_SAFE;
    app->faults = (uint16_t)(app->faults | fault);
}

void fw_app_set_key(fw_app_t *app, const uint8_t key[FW_KEY_LEN])
{
    cmac_init(&app->cmd_key, key);
    app->cmd_key_set = 1;
}

/* SecOC-style: the MAC first, so a forgery learns nothing from the checks
 * behind it; then the freshness: after the last accepted (else a replay),
 * near this cycle (else stale: held back, or recorded before a restart). */
static int authentic_and_fresh(fw_app_t *app, const fw_frame_t *f, uint32_t freshness)
{
    uint8_t msg[2u + FW_CMD_AUTH_LEN];
    msg[0] = (uint8_t)(f->id & 0xFFu);
    msg[1] = (uint8_t)(f->id >> 8);
    memcpy(&msg[2], &f->data[1], FW_CMD_AUTH_LEN);
    if (!app->cmd_key_set ||
        !cmac_verify(&app->cmd_key, msg, sizeof(msg), &f->data[FW_CMD_MAC_OFFSET], FW_CMD_MAC_LEN)) {
        count(&app->counters.cmd_forged);
        return 0;
    }
    if (app->cmd_has_last && freshness <= app->cmd_last_freshness) {
        count(&app->counters.cmd_replayed);
        return 0;
    }
    const uint64_t cycle = app->cycle;
    if ((uint64_t)freshness + FW_FRESH_PAST_CYCLES < cycle || freshness > cycle + FW_FRESH_AHEAD_CYCLES) {
        count(&app->counters.cmd_stale);
        return 0;
    }
    return 1;
}

static void rx_fw_cmd(fw_app_t *app, const fw_frame_t *f)
{
    struct biped_fw_cmd_t m;
    biped_fw_cmd_unpack(&m, f->data, f->len);
    if (!authentic_and_fresh(app, f, m.fc_freshness)) {
        return;
    }
    if (!biped_fw_cmd_fc_command_is_in_range(m.fc_command) ||
        !biped_fw_cmd_fc_comp_mode_is_in_range(m.fc_comp_mode) ||
        !biped_fw_cmd_fc_k_gain_is_in_range(m.fc_k_gain) ||
        !biped_fw_cmd_fc_boundary_is_in_range(m.fc_boundary)) {
        count(&app->counters.rx_out_of_range);
        return;
    }
    /* The harness increments the counter per command: a repeat is a replay. */
    if (app->cmd_has_last && m.fc_counter == app->cmd_last_counter) {
        count(&app->counters.rx_stale);
        return;
    }
    app->cmd_has_last = 1;
    app->cmd_last_counter = m.fc_counter;
    app->cmd_last_freshness = m.fc_freshness;
    count(&app->counters.cmd_accepted);

    /* The compensator's switch and parameters take effect in this cycle's
     * control step (fw_app_end_cycle runs after the frames of the cycle). */
    if (m.fc_comp_mode == BIPED_FW_CMD_FC_COMP_MODE_OFF_CHOICE) {
        app->cfg.comp.enabled = 0;
    } else if (m.fc_comp_mode == BIPED_FW_CMD_FC_COMP_MODE_ON_CHOICE) {
        app->cfg.comp.enabled = 1;
    }
    if (m.fc_params_valid) {
        app->cfg.comp.k_gain = qr_from_real(FW_DECODE(FW_CMD_FC_K_GAIN, m.fc_k_gain));
        app->cfg.comp.band_m = qr_from_real(FW_DECODE(FW_CMD_FC_BOUNDARY, m.fc_boundary));
    }

    switch (m.fc_command) {
    case BIPED_FW_CMD_FC_COMMAND_STAND_CHOICE:
        if (app->state == FW_STATE_STANDBY) {
            app->state = FW_STATE_STAND;
        }
        break;
    case BIPED_FW_CMD_FC_COMMAND_STANDBY_CHOICE:
        if (app->state == FW_STATE_STAND || app->state == FW_STATE_WALK) {
            app->state = FW_STATE_STANDBY;
            app->walk_pending = 0;
        }
        break;
    case BIPED_FW_CMD_FC_COMMAND_WALK_CHOICE:
        if (app->state == FW_STATE_STANDBY || app->state == FW_STATE_STAND) {
            app->state = FW_STATE_STAND;
            app->walk_pending = 1;
            app->walk_planned = 0;   /* a plan from an earlier request is stale */
        }
        break;
    case BIPED_FW_CMD_FC_COMMAND_SAFE_CHOICE:
        enter_safe(app, FW_FAULT_COMMANDED_SAFE);
        break;
    case BIPED_FW_CMD_FC_COMMAND_RESET_CHOICE:
        /* Leaving SAFE needs live feedback from every device. */
        if (app->state == FW_STATE_SAFE && app->last_complete_cycle + 1u >= app->cycle) {
            app->state = FW_STATE_STANDBY;
            app->faults = 0;
        }
        break;
    default:
        break;
    }
}

typedef struct {
    uint32_t id;
    uint8_t len;
    void (*handle)(fw_app_t *app, const fw_frame_t *f);
} rx_route_t;

static const rx_route_t k_routes[] = {
    { BIPED_LEG_FB_L_FRAME_ID, BIPED_LEG_FB_L_LENGTH, rx_leg_fb_l },
    { BIPED_LEG_FB_R_FRAME_ID, BIPED_LEG_FB_R_LENGTH, rx_leg_fb_r },
    { BIPED_FOOT_FT_L_FRAME_ID, BIPED_FOOT_FT_L_LENGTH, rx_foot_ft_l },
    { BIPED_FOOT_FT_R_FRAME_ID, BIPED_FOOT_FT_R_LENGTH, rx_foot_ft_r },
    { BIPED_IMU_DATA_FRAME_ID, BIPED_IMU_DATA_LENGTH, rx_imu },
    { BIPED_FW_CMD_FRAME_ID, BIPED_FW_CMD_LENGTH, rx_fw_cmd },
};

void fw_app_rx(fw_app_t *app, const fw_frame_t *frame)
{
    for (size_t i = 0; i < sizeof(k_routes) / sizeof(k_routes[0]); ++i) {
        const rx_route_t *route = &k_routes[i];
        if (route->id != frame->id) {
            continue;
        }
        if (frame->len < route->len && frame->id == BIPED_FW_CMD_FRAME_ID) {
            /* A command without room for its whole MAC: an attack on the
             * authentication as much as a length error. */
            count(&app->counters.cmd_mac_short);
        } else if (frame->len != route->len) {
            count(&app->counters.rx_bad_len);
        } else if (!e2e_check(frame->id, frame->data, frame->len)) {
            count(&app->counters.rx_bad_crc);
        } else {
            route->handle(app, frame);
        }
        return;
    }
    count(&app->counters.rx_unknown);
}

int fw_app_feedback_complete(const fw_app_t *app)
{
    for (int d = 0; d < FW_DEV_COUNT; ++d) {
        if (!app->dev[d].fresh) {
            return 0;
        }
    }
    return 1;
}

uint32_t fw_app_silent_cycles(const fw_app_t *app)
{
    uint32_t least = UINT32_MAX;
    for (int d = 0; d < FW_DEV_COUNT; ++d) {
        if (app->dev[d].missed_in_row < least) {
            least = app->dev[d].missed_in_row;
        }
    }
    return app->state == FW_STATE_SAFE ? least : 0u;
}

static void run_watchdog(fw_app_t *app)
{
    int complete = 1;
    for (int d = 0; d < FW_DEV_COUNT; ++d) {
        fw_dev_slot_t *slot = &app->dev[d];
        if (slot->fresh) {
            continue;
        }
        complete = 0;
        count(&app->counters.fb_missed);
        if (slot->missed_in_row < UINT32_MAX) {
            ++slot->missed_in_row;
        }
        if (slot->missed_in_row >= app->cfg.watchdog_cycles) {
            enter_safe(app, (uint16_t)FW_FAULT_WD(d));
        }
    }
    if (complete) {
        app->last_complete_cycle = app->cycle;
    }
}

/* SAFE torque law: joint damping only, tau = -kd * qd, on drives whose
 * feedback is fresh this cycle; zero torque where the velocity is unknown.
 * The robot then sinks slowly instead of being driven on stale data. */
static void safe_torques(const fw_app_t *app, joint_cmd_t *cmd)
{
    for (int leg = 0; leg < 2; ++leg) {
        const int fresh = app->dev[leg == LEG_LEFT ? FW_DEV_DRIVE_L : FW_DEV_DRIVE_R].fresh;
        for (int j = 0; j < ROBOT_LEG_JOINTS; ++j) {
            const int k = leg * ROBOT_LEG_JOINTS + j;
            const real_t tau = fresh ? -app->cfg.safe_kd_nms_per_rad * app->sensors.qd_rad_s[k] : R(0.0f);
            cmd->tau_nm[k] = real_clamp(real_sanitize(tau), -app->cfg.stand.tau_max_nm,
                                        app->cfg.stand.tau_max_nm);
        }
    }
}

static int all_devices_seen(const fw_app_t *app)
{
    for (int d = 0; d < FW_DEV_COUNT; ++d) {
        if (!app->dev[d].has_last) {
            return 0;
        }
    }
    return 1;
}

/* The whole walk's solve runs in the last standing cycle (the posture
 * controller's, the cheapest kind), so that no cycle pays for the plan and
 * a walking cycle both; start_walk only places it. */
static void plan_walk(fw_app_t *app)
{
    (void)gait_plan_prepare(&app->plan, &app->cfg.gait);   /* out-of-range values are clamped, never rejected */
    app->walk_planned = 1;
}

/* The plan starts where the estimate says the robot stands. */
static void start_walk(fw_app_t *app)
{
    const est_output_t *e = est_output(&app->est);
    (void)gait_plan_place(&app->plan, e->base_x_m, e->base_z_m,
                          R(0.5f) * (e->ankle_x_m[LEG_LEFT] + e->ankle_x_m[LEG_RIGHT]));
    /* The DCM law's and the stepping's pendulum is the plan's. */
    app->cfg.walk.dcm.omega_rad_s = app->plan.omega_rad_s;
    app->cfg.walk.dcm.dt_s = app->cfg.dt_s;
    app->cfg.step_adjust.omega_rad_s = app->plan.omega_rad_s;
    app->cfg.step_adjust.swing_com_ratio = app->plan.p.swing_com_ratio;
    app->cfg.step_adjust.swing_height_m = app->plan.swing_height_m;
    app->cfg.step_adjust.dt_s = app->cfg.dt_s;
    /* Re-planned steps pass low past the support foot: with stepping, a
     * swing's contact in the first half of its single support is a scuff. */
    app->cfg.walk.touchdown_min_phase = app->cfg.step_adjust.enabled ? R(0.5f) : R(0.0f);
    sa_reset(&app->sa);
    app->walk_start_cycle = app->cycle;
    for (int leg = 0; leg < 2; ++leg) {
        gait_contact_reset(&app->contact[leg], 1);
    }
    walk_state_reset(&app->walk_state);
    app->state = FW_STATE_WALK;
    app->walk_pending = 0;
    app->walk_planned = 0;
}

static void freeze(gait_state_t *s)
{
    s->xd_m_s = s->zd_m_s = s->pitchd_rad_s = R(0.0f);
    s->xdd_m_s2 = s->zdd_m_s2 = s->pitchdd_rad_s2 = R(0.0f);
}

static void gait_reference(fw_app_t *app)
{
    /* The stepping's timing may have moved the gait on (0 unless it did). */
    real_t t = (real_t)(app->cycle - app->walk_start_cycle) * app->cfg.dt_s + app->sa.time_skip_s;
    const int hold = app->cfg.hold_at_s >= R(0.0f) && t >= app->cfg.hold_at_s;
    if (hold) {
        t = app->cfg.hold_at_s;
    }
    gait_eval(&app->plan, t, &app->ref);
    if (hold) {
        freeze(&app->ref.base);
        freeze(&app->ref.foot[LEG_LEFT]);
        freeze(&app->ref.foot[LEG_RIGHT]);
        app->ref.u_m_s2 = R(0.0f);
    }
    walk_roles(&app->cfg.walk, &app->ref, &app->roles);
}

/* A drive whose feedback is missing or rejected: its angles move on with the
 * last accepted rates until the watchdog trips, because a held angle soon puts
 * the walking controller's torques off while the joint moves on. */
static void extrapolate_stale_drives(fw_app_t *app)
{
    for (int leg = 0; leg < 2; ++leg) {
        const fw_dev_slot_t *slot = &app->dev[leg == LEG_LEFT ? FW_DEV_DRIVE_L : FW_DEV_DRIVE_R];
        if (slot->fresh || !slot->has_last) {
            continue;
        }
        for (int j = 0; j < ROBOT_LEG_JOINTS; ++j) {
            const int k = leg * ROBOT_LEG_JOINTS + j;
            app->sensors.q_rad[k] = real_clamp(app->sensors.q_rad[k] + app->sensors.qd_rad_s[k] * app->cfg.dt_s,
                                               BIPED_LEG_FB_L_Q_HIP_L_MIN_F, BIPED_LEG_FB_L_Q_HIP_L_MAX_F);
        }
    }
}

/* The estimator starts with the first complete set of feedback and then
 * runs in every state, so that walking can start from a settled estimate.
 * Returns 0 until it has started. */
static int estimator_started(fw_app_t *app)
{
    if (!app->est_ready && all_devices_seen(app)) {
        est_init(&app->est, &app->cfg.est, app->sensors.q_rad, app->sensors.base_pitch_rad);
        app->est_ready = 1;
    }
    return app->est_ready;
}

/* STAND to WALK: planned one cycle, walking the next. A walk pending from
 * the start begins at walk_settle_cycles, one asked for later (FW_CMD WALK)
 * a cycle after the request. */
static void advance_to_walk(fw_app_t *app)
{
    if (app->walk_pending && app->state == FW_STATE_STAND && app->cycle + 1u >= app->cfg.walk_settle_cycles) {
        if (app->walk_planned && app->cycle >= app->cfg.walk_settle_cycles) {
            start_walk(app);
        } else if (!app->walk_planned) {
            plan_walk(app);
        }
    }
}

/* The gait's reference of this cycle while walking, and the feet it has
 * the estimator stand on (EST_SUPPORT_*): the supporting one, and an
 * accepting one the touchdown detector has down. */
static unsigned gait_support(fw_app_t *app)
{
    app->support_leg = -1;
    if (app->state != FW_STATE_WALK) {
        return EST_SUPPORT_BOTH;
    }
    gait_reference(app);
    unsigned support = 0;
    for (int leg = 0; leg < 2; ++leg) {
        if (app->roles.role[leg] == WALK_ROLE_SUPPORT) {
            support |= 1u << leg;
            app->support_leg = leg;
        } else if (app->roles.role[leg] == WALK_ROLE_ACCEPT && app->contact[leg].in_contact) {
            support |= 1u << leg;
        }
    }
    return support;
}

static void estimate(fw_app_t *app, unsigned support)
{
    const stand_input_t *sn = &app->sensors;
    est_input_t in;
    for (int k = 0; k < ROBOT_NUM_JOINTS; ++k) {
        in.q_rad[k] = sn->q_rad[k];
        in.qd_rad_s[k] = sn->qd_rad_s[k];
    }
    in.pitch_rad = sn->base_pitch_rad;
    in.pitch_rate_rad_s = sn->base_pitch_rate_rad_s;
    in.imu_ax_m_s2 = app->imu_ax_m_s2;
    in.imu_az_m_s2 = app->imu_az_m_s2;
    in.foot_fz_n[LEG_LEFT] = sn->foot_fz_n[LEG_LEFT];
    in.foot_fz_n[LEG_RIGHT] = sn->foot_fz_n[LEG_RIGHT];
    in.support = support;
    est_update(&app->est, &app->cfg.est, &in);
}

/* The sensed ZMP from the foot sensors at the estimated ankles, relative
 * to the supporting ankle (or the ankles' midpoint); returns that ankle. */
static real_t sense_zmp(fw_app_t *app)
{
    const stand_input_t *sn = &app->sensors;
    const est_output_t *e = est_output(&app->est);
    zmp_foot_t feet[2];
    for (int leg = 0; leg < 2; ++leg) {
        feet[leg].fx_n = sn->foot_fx_n[leg];
        feet[leg].fz_n = sn->foot_fz_n[leg];
        feet[leg].my_nm = sn->foot_my_nm[leg];
        feet[leg].ankle_x_m = e->ankle_x_m[leg];
        feet[leg].ankle_z_m = e->ankle_z_m[leg];
    }
    zmp_sense(&app->cfg.zmp, feet, &app->zmp);
    const real_t ref_x = app->support_leg >= 0 ? e->ankle_x_m[app->support_leg]
                                               : R(0.5f) * (e->ankle_x_m[LEG_LEFT] + e->ankle_x_m[LEG_RIGHT]);
    app->zmp_rel_m = zmp_relative(&app->zmp, ref_x);
    return ref_x;
}

/* The footholds re-planned from this cycle's DCM (stepping off: the plan
 * as is). */
static void adjust_steps(fw_app_t *app)
{
    if (app->state != FW_STATE_WALK) {
        return;
    }
    const est_output_t *e = est_output(&app->est);
    const sa_input_t sa_in = { e->base_x_m, e->vx_m_s,
                               { app->contact[LEG_LEFT].in_contact, app->contact[LEG_RIGHT].in_contact } };
    sa_step(&app->cfg.step_adjust, &app->sa, &sa_in, &app->ref);
}

static void compensate(fw_app_t *app, real_t support_x_m);

/* The cycle's perception and planning, in order: touchdown detection, the
 * state transition to WALK, the gait reference, the estimate, the sensed
 * ZMP, the stepping and the ZMP compensator. */
static void perceive_and_plan(fw_app_t *app)
{
    extrapolate_stale_drives(app);
    if (!estimator_started(app)) {
        return;
    }
    for (int leg = 0; leg < 2; ++leg) {
        (void)gait_contact_update(&app->cfg.contact, &app->contact[leg], app->sensors.foot_fz_n[leg]);
    }
    advance_to_walk(app);
    estimate(app, gait_support(app));
    const real_t support_x_m = sense_zmp(app);
    adjust_steps(app);
    compensate(app, support_x_m);
}

/* Single support only: in a double support the ZMP travels from the rear
 * ankle to the front one by design, and a band around either would call that
 * a fault (docs/compensator.md). An offset in progress returns along its cubic. */
static void compensate(fw_app_t *app, real_t support_x_m)
{
    if (app->state != FW_STATE_WALK) {
        zc_reset(&app->zc);
        memset(&app->zc_out, 0, sizeof(app->zc_out));
        return;
    }
    const est_output_t *e = est_output(&app->est);
    const gait_ref_t *r = &app->ref;
    /* A swing foot already down (early touchdown, a push that hurried the
     * robot onto it) makes it a double support: the ZMP heads for that foot
     * by right, and a band around the rear ankle would call it a fault. */
    const int swing = cu_other_leg(app->support_leg);
    /* A landing being moved (capture-point stepping), or about to be, takes
     * the balance over: the step is placed for the plan's pendulum and the
     * ankle on its sole's edge, and a base lifted or lowered changes both. */
    const int stepping = sa_moving(&app->cfg.step_adjust, &app->sa);
    /* The DCM law holds a capture point inside the sole by itself; a lift
     * there is paid back by a lowering that brakes less through the next
     * support. Last cycle's verdict: the law runs after this. */
    const int dcm_holds = app->cfg.walk.balance == WALK_BALANCE_DCM && !app->walk_out.dcm_beyond;
    const int single = r->phase == GAIT_PHASE_SS && app->support_leg >= 0 && !app->contact[swing].in_contact &&
                       !stepping && !dcm_holds;
    zc_input_t in;
    in.zmp_valid = app->zmp.valid && single;
    in.zmp_rel_m = qr_from_real(app->zmp_rel_m);
    in.base_rel_m = qr_from_real(e->base_x_m - support_x_m);
    in.base_xdd_m_s2 = qr_from_real(r->base.xdd_m_s2);
    in.base_z_m = qr_from_real(e->base_z_m);
    in.swing_rel_m = qr_from_real(r->swing_com_x_m - support_x_m);
    in.swing_z_m = qr_from_real(r->swing_com_z_m);
    in.swing_xdd_m_s2 = qr_from_real(r->swing_com_xdd_m_s2);
    in.swing_zdd_m_s2 = qr_from_real(r->swing_com_zdd_m_s2);
    in.fz_total_n = qr_from_real(app->sensors.foot_fz_n[LEG_LEFT] + app->sensors.foot_fz_n[LEG_RIGHT]);
    in.single_support = single;
    zc_step(&app->cfg.comp, &app->zc, &in, &app->zc_out);
}

static void walk_torques(fw_app_t *app)
{
    const est_output_t *e = est_output(&app->est);
    const stand_input_t *sn = &app->sensors;
    walk_input_t in;
    in.q[FBD_BASE_X] = e->base_x_m;
    in.q[FBD_BASE_Z] = e->base_z_m;
    in.q[FBD_BASE_PITCH] = e->pitch_rad;
    in.qd[FBD_BASE_X] = e->vx_m_s;
    in.qd[FBD_BASE_Z] = e->vz_m_s;
    in.qd[FBD_BASE_PITCH] = e->wy_rad_s;
    for (int k = 0; k < ROBOT_NUM_JOINTS; ++k) {
        in.q[FBD_JOINT0 + k] = sn->q_rad[k];
        in.qd[FBD_JOINT0 + k] = sn->qd_rad_s[k];
    }
    for (int leg = 0; leg < 2; ++leg) {
        in.foot[leg].fx_n = sn->foot_fx_n[leg];
        in.foot[leg].fz_n = sn->foot_fz_n[leg];
        in.foot[leg].my_nm = sn->foot_my_nm[leg];
        in.contact[leg] = app->contact[leg].in_contact;
    }
    in.ref = &app->ref;
    in.roles = app->roles;
    in.base_dz_m = qr_to_real(app->zc_out.dz_m);
    in.base_dzd_m_s = qr_to_real(app->zc_out.dzd_m_s);
    in.base_dzdd_m_s2 = qr_to_real(app->zc_out.dzdd_m_s2);
    walk_ctrl_step(&app->cfg.walk, &app->walk_state, &in, &app->walk_out);
    for (int k = 0; k < ROBOT_NUM_JOINTS; ++k) {
        app->tau_cmd.tau_nm[k] = app->walk_out.tau_nm[k];
    }
}

static void compute_torques(fw_app_t *app)
{
    switch (app->state) {
    case FW_STATE_STAND:
        stand_ctrl_step(&app->cfg.stand, &app->sensors, &app->tau_cmd);
        break;
    case FW_STATE_WALK:
        walk_torques(app);
        break;
    case FW_STATE_SAFE:
        safe_torques(app, &app->tau_cmd);
        break;
    case FW_STATE_STANDBY:
    default:
        memset(&app->tau_cmd, 0, sizeof(app->tau_cmd));
        break;
    }
}

static void seal(fw_frame_t *f, uint32_t id, int len)
{
    f->id = id;
    f->len = (uint8_t)len;
    e2e_seal(id, f->data, f->len);
}

static size_t pack_commands(const fw_app_t *app, fw_frame_t *out)
{
    const real_t *t = app->tau_cmd.tau_nm;
    const uint8_t counter = (uint8_t)(app->cycle & 0xFFu);
    struct biped_leg_cmd_l_t l;
    struct biped_leg_cmd_r_t r;

    biped_leg_cmd_l_init(&l);
    l.cmd_l_counter = counter;
    l.tau_cmd_hip_l = (int16_t)FW_ENCODE(LEG_CMD_L_TAU_CMD_HIP_L, t[0]);
    l.tau_cmd_knee_l = (int16_t)FW_ENCODE(LEG_CMD_L_TAU_CMD_KNEE_L, t[1]);
    l.tau_cmd_ankle_l = (int16_t)FW_ENCODE(LEG_CMD_L_TAU_CMD_ANKLE_L, t[2]);
    memset(&out[0], 0, sizeof(out[0]));
    seal(&out[0], BIPED_LEG_CMD_L_FRAME_ID, biped_leg_cmd_l_pack(out[0].data, &l, FW_FRAME_MAX_LEN));

    biped_leg_cmd_r_init(&r);
    r.cmd_r_counter = counter;
    r.tau_cmd_hip_r = (int16_t)FW_ENCODE(LEG_CMD_R_TAU_CMD_HIP_R, t[3]);
    r.tau_cmd_knee_r = (int16_t)FW_ENCODE(LEG_CMD_R_TAU_CMD_KNEE_R, t[4]);
    r.tau_cmd_ankle_r = (int16_t)FW_ENCODE(LEG_CMD_R_TAU_CMD_ANKLE_R, t[5]);
    memset(&out[1], 0, sizeof(out[1]));
    seal(&out[1], BIPED_LEG_CMD_R_FRAME_ID, biped_leg_cmd_r_pack(out[1].data, &r, FW_FRAME_MAX_LEN));
    return 2;
}

/* One diagnostic counter rides in each status frame (st_diag_sel =
 * cycle mod FW_DIAG_SLOTS): every counter refreshes each 12 ms and the bus
 * carries no frame of its own for them (docs/protocol.md, bus budget). */
#define FW_DIAG_SLOTS 12u
static void set_diag_slot(const fw_app_t *app, struct biped_fw_status_t *s)
{
    const fw_counters_t *c = &app->counters;
    s->st_diag_sel = (uint8_t)(app->cycle % FW_DIAG_SLOTS);
    switch (s->st_diag_sel) {
    case 0: s->dg_rx_unknown = c->rx_unknown; break;
    case 1: s->dg_rx_bad_len = c->rx_bad_len; break;
    case 2: s->dg_rx_bad_crc = c->rx_bad_crc; break;
    case 3: s->dg_rx_out_of_range = c->rx_out_of_range; break;
    case 4: s->dg_rx_stale = c->rx_stale; break;
    case 5: s->dg_fb_missed = c->fb_missed; break;
    case 6: s->dg_last_fb_cycle_lo = (uint16_t)(app->last_complete_cycle & 0xFFFFu); break;
    case 7: s->dg_cmd_accepted = c->cmd_accepted; break;
    case 8: s->dg_cmd_forged = c->cmd_forged; break;
    case 9: s->dg_cmd_replayed = c->cmd_replayed; break;
    case 10: s->dg_cmd_stale = c->cmd_stale; break;
    default: s->dg_cmd_mac_short = c->cmd_mac_short; break;
    }
}

static void pack_status(const fw_app_t *app, fw_frame_t *out)
{
    struct biped_fw_status_t s;
    biped_fw_status_init(&s);
    s.st_counter = (uint8_t)(app->cycle & 0xFFu);
    s.st_cycle = app->cycle;
    s.st_state = (uint8_t)app->state;
    s.st_faults = app->faults;
    if (app->state == FW_STATE_WALK) {
        /* The feet on the ground: the supporting ones and a swing foot the
         * touchdown detector already has down (an early touchdown ends the
         * single support for the ZMP, whatever the schedule says). */
        unsigned feet = est_output(&app->est)->support & 3u;
        for (int leg = 0; leg < 2; ++leg) {
            if (app->contact[leg].in_contact) {
                feet |= (leg == LEG_LEFT) ? 1u : 2u;
            }
        }
        s.st_support = (uint8_t)feet;
        s.st_gait_phase = (uint8_t)app->ref.segment;
    } else {
        /* Both feet carry load while standing: double support. */
        s.st_support = (app->state == FW_STATE_STAND) ? 3u : 0u;
        s.st_gait_phase = FW_GAIT_PHASE_NONE;
    }
    s.st_zmp_valid = (uint8_t)(app->zmp.valid != 0);
    if (app->zmp.valid) {
        s.st_zmp_rel_x = (int16_t)FW_ENCODE(FW_STATUS_ST_ZMP_REL_X, app->zmp_rel_m);
    }
    if (app->est_ready) {
        const est_output_t *e = est_output(&app->est);
        s.st_est_x = (int16_t)FW_ENCODE(FW_STATUS_ST_EST_X, e->base_x_m);
        s.st_est_z = (int16_t)FW_ENCODE(FW_STATUS_ST_EST_Z, e->base_z_m);
        s.st_est_pitch = (int16_t)FW_ENCODE(FW_STATUS_ST_EST_PITCH, e->pitch_rad);
        s.st_est_vx = (int16_t)FW_ENCODE(FW_STATUS_ST_EST_VX, e->vx_m_s);
    }
    s.st_comp_active = (uint8_t)(app->zc_out.mode == ZC_ACTIVE);
    s.st_base_zdd_des = (int16_t)FW_ENCODE(FW_STATUS_ST_BASE_ZDD_DES, qr_to_real(app->zc_out.dzdd_m_s2));
    s.st_e_acc = (int16_t)FW_ENCODE(FW_STATUS_ST_E_ACC, qr_to_real(app->zc_out.e_acc_m_s2));
    s.st_comp_dz = (int16_t)FW_ENCODE(FW_STATUS_ST_COMP_DZ, qr_to_real(app->zc_out.dz_m));
    /* The gain and band the node applies, within the frame's generated range
     * (which is FW_CMD's: a value the node accepts is a value it can report). */
    s.st_k_gain = (uint16_t)FW_ENCODE(FW_STATUS_ST_K_GAIN, app->cfg.comp.enabled ? qr_to_real(app->cfg.comp.k_gain) : R(0.0f));
    s.st_band = (uint16_t)FW_ENCODE(FW_STATUS_ST_BAND, qr_to_real(app->cfg.comp.band_m));
    set_diag_slot(app, &s);
    memset(out, 0, sizeof(*out));
    seal(out, BIPED_FW_STATUS_FRAME_ID, biped_fw_status_pack(out->data, &s, FW_FRAME_MAX_LEN));
}

size_t fw_app_end_cycle(fw_app_t *app, fw_frame_t *out, size_t max_frames)
{
    size_t n = 0;
    run_watchdog(app);
    perceive_and_plan(app);
    compute_torques(app);
    if (max_frames >= FW_APP_MAX_TX) {
        n += pack_commands(app, &out[n]);
        pack_status(app, &out[n++]);
    }
    ++app->cycle;
    return n;
}

int fw_app_format_stats(const fw_app_t *app, char *buf, size_t len)
{
    const fw_counters_t *c = &app->counters;
    return snprintf(buf, len,
                    "\"cycles\": %u, \"state\": %d, \"faults\": %u, \"rx_unknown\": %u, "
                    "\"rx_bad_len\": %u, \"rx_bad_crc\": %u, \"rx_out_of_range\": %u, "
                    "\"rx_stale\": %u, \"fb_missed\": %u, \"cmd_accepted\": %u, "
                    "\"cmd_forged\": %u, \"cmd_replayed\": %u, \"cmd_stale\": %u, \"cmd_mac_short\": %u, "
                    "\"last_complete_cycle\": %u",
                    (unsigned)app->cycle, (int)app->state, (unsigned)app->faults, c->rx_unknown,
                    c->rx_bad_len, c->rx_bad_crc, c->rx_out_of_range, c->rx_stale, c->fb_missed,
                    c->cmd_accepted, c->cmd_forged, c->cmd_replayed, c->cmd_stale, c->cmd_mac_short,
                    (unsigned)app->last_complete_cycle);
}
