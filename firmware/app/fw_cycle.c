/* One control cycle of the node (docs/firmware.md, "One control cycle"):
 * SYNC(k) out, and at the cycle's end the watchdog, perception and
 * planning, the torques of the state's law, and the frames to send. */
#include "fw_app.h"
#include "fw_app_internal.h"

#include <stdio.h>
#include <string.h>

#include "biped.h"          /* generated from protocol/biped.dbc at build time */
#include "biped_limits.h"   /* the encoder range a stale drive is extrapolated within */
#include "core_util.h"
#include "e2e.h"

void fw_app_init(fw_app_t *app, const fw_config_t *cfg)
{
    memset(app, 0, sizeof(*app));
    app->cfg = *cfg;
    /* The last guard: the tables' ranges (the options that set them refuse
     * a value outside first, with a message). */
    fw_config_clamp(&app->cfg);
    (void)walk_params_clamp(&app->cfg.walk);
    walk_params_derive(&app->cfg.walk);
    /* What FW_CMD, PARAM_SET and the walk's start change is the app's
     * state; the set-up stays as started. */
    app->params = app->cfg;
    app->state = FW_STATE_STANDBY;
    app->support_leg = -1;
    if (app->params.autostart) {
        app->state = FW_STATE_STAND;
        /* Walking starts once the estimator has its first feedback. */
        app->walk_pending = app->params.walk_at_start;
    }
}

void fw_app_begin_cycle(fw_app_t *app, bus_frame_t *sync_out)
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


/* SAFE torque law: joint damping only, tau = -kd * qd, on drives whose
 * feedback is fresh this cycle; zero torque where the velocity is unknown.
 * The robot then sinks slowly instead of being driven on stale data. */
static void safe_torques(const fw_app_t *app, joint_cmd_t *cmd)
{
    for (int leg = 0; leg < 2; ++leg) {
        const int fresh = app->dev[leg == LEG_LEFT ? FW_DEV_DRIVE_L : FW_DEV_DRIVE_R].fresh;
        for (int j = 0; j < ROBOT_LEG_JOINTS; ++j) {
            const int k = leg * ROBOT_LEG_JOINTS + j;
            const real_t tau = fresh ? -app->params.safe_kd_nms_per_rad * app->sensors.qd_rad_s[k] : R(0.0f);
            cmd->tau_nm[k] = real_clamp(real_sanitize(tau), -app->params.stand.tau_max_nm,
                                        app->params.stand.tau_max_nm);
        }
    }
}


static void freeze(gait_state_t *s)
{
    s->xd_m_s = s->zd_m_s = s->pitchd_rad_s = R(0.0f);
    s->xdd_m_s2 = s->zdd_m_s2 = s->pitchdd_rad_s2 = R(0.0f);
}

static void gait_reference(fw_app_t *app)
{
    /* The stepping's timing may have moved the gait on (0 unless it did). */
    real_t t = (real_t)(app->cycle - app->walk_start_cycle) * app->params.dt_s + app->sa.time_skip_s;
    const int hold = app->params.hold_at_s >= R(0.0f) && t >= app->params.hold_at_s;
    if (hold) {
        t = app->params.hold_at_s;
    }
    gait_eval(&app->plan, t, &app->ref);
    if (hold) {
        freeze(&app->ref.base);
        freeze(&app->ref.foot[LEG_LEFT]);
        freeze(&app->ref.foot[LEG_RIGHT]);
        app->ref.u_m_s2 = R(0.0f);
    }
    walk_roles(&app->params.walk, &app->ref, &app->roles);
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
            app->sensors.q_rad[k] = real_clamp(app->sensors.q_rad[k] + app->sensors.qd_rad_s[k] * app->params.dt_s,
                                               BIPED_LEG_FB_L_Q_HIP_L_MIN_F, BIPED_LEG_FB_L_Q_HIP_L_MAX_F);
        }
    }
}

/* The estimator starts with the first complete set of feedback and then
 * runs in every state, so that walking can start from a settled estimate.
 * Returns 0 until it has started. */
static int estimator_started(fw_app_t *app)
{
    if (!app->est_ready && fw_state_all_devices_seen(app)) {
        est_init(&app->est, &app->params.est, app->sensors.q_rad, app->sensors.base_pitch_rad);
        app->est_ready = 1;
    }
    return app->est_ready;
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
    est_update(&app->est, &app->params.est, &in);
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
    zmp_sense(&app->params.zmp, feet, &app->zmp);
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
    sa_step(&app->params.step_adjust, &app->sa, &sa_in, &app->ref);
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
        (void)gait_contact_update(&app->params.contact, &app->contact[leg], app->sensors.foot_fz_n[leg]);
    }
    fw_state_advance_to_walk(app);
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
    /* The DCM law's verdict is last cycle's: the law runs after this. */
    const zc_gate_t gate = { r->phase == GAIT_PHASE_SS && app->support_leg >= 0,
                             app->contact[cu_other_leg(app->support_leg)].in_contact,
                             sa_moving(&app->params.step_adjust, &app->sa),
                             app->params.walk.balance == WALK_BALANCE_DCM, app->walk_out.dcm_beyond };
    /* No lift begun too late to stop before the touchdown: still up at the
     * landing, the landing foot took its weight late and the push's end
     * fell on the rear foot alone. */
    const int single = zc_may_act(&gate) &&
                       (app->zc.mode != ZC_IDLE ||
                        zc_lift_fits(&app->params.comp, qr_from_real(r->phase_duration_s - r->phase_time_s)));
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
    zc_step(&app->params.comp, &app->zc, &in, &app->zc_out);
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
    walk_ctrl_step(&app->params.walk, &app->walk_state, &in, &app->walk_out);
    for (int k = 0; k < ROBOT_NUM_JOINTS; ++k) {
        app->tau_cmd.tau_nm[k] = app->walk_out.tau_nm[k];
    }
}

static void compute_torques(fw_app_t *app)
{
    switch (app->state) {
    case FW_STATE_STAND:
        stand_ctrl_step(&app->params.stand, &app->sensors, &app->tau_cmd);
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


size_t fw_app_end_cycle(fw_app_t *app, bus_frame_t *out, size_t max_frames)
{
    size_t n = 0;
    fw_state_watchdog(app);
    perceive_and_plan(app);
    compute_torques(app);
    if (max_frames >= FW_APP_MAX_TX) {
        n += fw_tx_commands(app, &out[n]);
        fw_tx_status(app, &out[n++]);
        if (app->param_due.pending) {
            fw_tx_param_value(app, &out[n++]);
        }
        app->param_due = app->param_next;
        app->param_next.pending = 0u;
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
                    "\"last_complete_cycle\": %u, \"param_got\": %u, \"param_set\": %u, \"param_refused\": %u",
                    (unsigned)app->cycle, (int)app->state, (unsigned)app->faults, c->rx_unknown,
                    c->rx_bad_len, c->rx_bad_crc, c->rx_out_of_range, c->rx_stale, c->fb_missed,
                    c->cmd_accepted, c->cmd_forged, c->cmd_replayed, c->cmd_stale, c->cmd_mac_short,
                    (unsigned)app->last_complete_cycle, app->param_counters.got, app->param_counters.set,
                    app->param_counters.refused);
}
