/* The node's state machine (docs/firmware.md, "State machine"): STANDBY,
 * STAND, WALK and SAFE, the moves FW_CMD asks for, the walk's start once
 * the estimator is ready, and the watchdog that latches SAFE. */
#include "fw_app.h"
#include "fw_app_internal.h"

#include "biped.h"          /* FW_CMD's command values, PARAM_VALUE's statuses */
#include "fw_params.h"

void fw_state_enter_safe(fw_app_t *app, uint16_t fault)
{
    app->state = FW_STATE_SAFE;
    app->faults = (uint16_t)(app->faults | fault);
}

/* FW_CMD's command, authentic and in range: the state machine's move. */
void fw_state_command(fw_app_t *app, unsigned command)
{
    switch (command) {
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
        fw_state_enter_safe(app, FW_FAULT_COMMANDED_SAFE);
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

void fw_state_watchdog(fw_app_t *app)
{
    int complete = 1;
    for (int d = 0; d < FW_DEV_COUNT; ++d) {
        fw_dev_slot_t *slot = &app->dev[d];
        if (slot->fresh) {
            continue;
        }
        complete = 0;
        fw_count(&app->counters.fb_missed);
        if (slot->missed_in_row < UINT32_MAX) {
            ++slot->missed_in_row;
        }
        if (slot->missed_in_row >= app->params.watchdog_cycles) {
            fw_state_enter_safe(app, (uint16_t)FW_FAULT_WD(d));
        }
    }
    if (complete) {
        app->last_complete_cycle = app->cycle;
    }
}


int fw_state_all_devices_seen(const fw_app_t *app)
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
    (void)gait_plan_prepare(&app->plan, &app->params.gait);   /* out-of-range values are clamped, never rejected */
    app->walk_planned = 1;
}

/* The plan starts where the estimate says the robot stands. */
static void start_walk(fw_app_t *app)
{
    const est_output_t *e = est_output(&app->est);
    (void)gait_plan_place(&app->plan, e->base_x_m, e->base_z_m,
                          R(0.5f) * (e->ankle_x_m[LEG_LEFT] + e->ankle_x_m[LEG_RIGHT]));
    /* The DCM law's and the stepping's pendulum is the plan's. */
    app->params.walk.dcm.omega_rad_s = app->plan.omega_rad_s;
    app->params.walk.dcm.dt_s = app->params.dt_s;
    app->params.step_adjust.omega_rad_s = app->plan.omega_rad_s;
    app->params.step_adjust.swing_com_ratio = app->plan.p.swing_com_ratio;
    app->params.step_adjust.swing_height_m = app->plan.swing_height_m;
    app->params.step_adjust.dt_s = app->params.dt_s;
    /* Re-planned steps pass low past the support foot. */
    if (app->params.step_adjust.enabled && app->params.walk.touchdown_min_phase < app->params.stepping_scuff_phase) {
        app->params.walk.touchdown_min_phase = app->params.stepping_scuff_phase;
    }
    fw_config_hold_modules(&app->params);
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


/* STAND to WALK: planned one cycle, walking the next. A walk pending from
 * the start begins at walk_settle_cycles, one asked for later (FW_CMD WALK)
 * a cycle after the request. */
void fw_state_advance_to_walk(fw_app_t *app)
{
    if (app->walk_pending && app->state == FW_STATE_STAND && app->cycle + 1u >= app->params.walk_settle_cycles) {
        if (app->walk_planned && app->cycle >= app->params.walk_settle_cycles) {
            start_walk(app);
        } else if (!app->walk_planned) {
            plan_walk(app);
        }
    }
}

/* This cycle's answer, unless one that outranks it is already there. */
static void reply(fw_app_t *app, uint16_t index, uint8_t status, uint8_t rank)
{
    fw_param_reply_t *r = &app->param_next;
    if (r->pending && r->rank > rank) {
        return;
    }
    r->pending = 1u;
    r->rank = rank;
    r->index = index;
    r->status = status;
}

void fw_state_param_reply(fw_app_t *app, uint16_t index, uint8_t status)
{
    reply(app, index, status, FW_REPLY_RANK_GET);
    fw_count(&app->param_counters.got);
}

void fw_state_param_refused(fw_app_t *app, uint16_t index, uint8_t status)
{
    fw_count(&app->param_counters.refused);
    reply(app, index, status,
          status == BIPED_PARAM_VALUE_PV_STATUS_UNAUTHENTIC_CHOICE ? FW_REPLY_RANK_UNAUTHENTIC : FW_REPLY_RANK_SET);
}

/* v into the parameters in force, and what follows from it: the foot
 * checked as a whole and applied, the walk's derived values. */
static uint8_t set_in_force(fw_app_t *app, const fw_param_t *p, real_t v)
{
    const real_t old = fw_param_get(&app->params, p);
    const int r = fw_param_set(&app->params, p, v);
    if (r != FW_PARAM_OK) {
        return r == FW_PARAM_DERIVED      ? BIPED_PARAM_VALUE_PV_STATUS_DERIVED_CHOICE
               : r == FW_PARAM_NOT_WHOLE ? BIPED_PARAM_VALUE_PV_STATUS_NOT_WHOLE_CHOICE
                                         : BIPED_PARAM_VALUE_PV_STATUS_OUT_OF_RANGE_CHOICE;
    }
    if (fw_foot_rule(&app->params.foot) != FW_FOOT_OK) {
        (void)fw_param_set(&app->params, p, old);
        return BIPED_PARAM_VALUE_PV_STATUS_FOOT_CHOICE;
    }
    fw_config_apply_foot(&app->params);
    fw_config_hold_modules(&app->params);
    walk_params_derive(&app->params.walk);
    return BIPED_PARAM_VALUE_PV_STATUS_OK_CHOICE;
}

/* Only in STANDBY: the controllers are idle, and the walk's plan, the
 * estimator's model and the compensator take the new value at their start. */
void fw_state_param_set(fw_app_t *app, uint16_t index, real_t v)
{
    fw_param_t p;
    uint8_t status = BIPED_PARAM_VALUE_PV_STATUS_NO_SUCH_PARAM_CHOICE;
    if (fw_param_at(index, &p)) {
        status = app->state != FW_STATE_STANDBY ? BIPED_PARAM_VALUE_PV_STATUS_NOT_STANDBY_CHOICE
                                                 : set_in_force(app, &p, v);
    }
    if (status != BIPED_PARAM_VALUE_PV_STATUS_OK_CHOICE) {
        fw_state_param_refused(app, index, status);
        return;
    }
    fw_count(&app->param_counters.set);
    reply(app, index, status, FW_REPLY_RANK_SET);
}
