/* The frames the node sends at a cycle's end, packed by the generated
 * codec and scaled in float (fw_scale.h), each sealed with its E2E CRC:
 * the two legs' torque commands and the status. */
#include "fw_app.h"
#include "fw_app_internal.h"

#include <string.h>

#include "biped.h"
#include "biped_limits.h"
#include "e2e.h"
#include "fw_params.h"
#include "fw_scale.h"

static void seal(bus_frame_t *f, uint32_t id, int len)
{
    f->id = id;
    f->len = (uint8_t)len;
    e2e_seal(id, f->data, f->len);
}

size_t fw_tx_commands(const fw_app_t *app, bus_frame_t *out)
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
    seal(&out[0], BIPED_LEG_CMD_L_FRAME_ID, biped_leg_cmd_l_pack(out[0].data, &l, BUS_FRAME_MAX_LEN));

    biped_leg_cmd_r_init(&r);
    r.cmd_r_counter = counter;
    r.tau_cmd_hip_r = (int16_t)FW_ENCODE(LEG_CMD_R_TAU_CMD_HIP_R, t[3]);
    r.tau_cmd_knee_r = (int16_t)FW_ENCODE(LEG_CMD_R_TAU_CMD_KNEE_R, t[4]);
    r.tau_cmd_ankle_r = (int16_t)FW_ENCODE(LEG_CMD_R_TAU_CMD_ANKLE_R, t[5]);
    memset(&out[1], 0, sizeof(out[1]));
    seal(&out[1], BIPED_LEG_CMD_R_FRAME_ID, biped_leg_cmd_r_pack(out[1].data, &r, BUS_FRAME_MAX_LEN));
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

void fw_tx_status(const fw_app_t *app, bus_frame_t *out)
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
    s.st_k_gain = (uint16_t)FW_ENCODE(FW_STATUS_ST_K_GAIN, app->params.comp.enabled ? qr_to_real(app->params.comp.k_gain) : R(0.0f));
    s.st_band = (uint16_t)FW_ENCODE(FW_STATUS_ST_BAND, qr_to_real(app->params.comp.band_m));
    set_diag_slot(app, &s);
    memset(out, 0, sizeof(*out));
    seal(out, BIPED_FW_STATUS_FRAME_ID, biped_fw_status_pack(out->data, &s, BUS_FRAME_MAX_LEN));
}

/* The reply to this cycle's PARAM_GET or PARAM_SET: the row's value in
 * force and what it is, and the status; a row's name travels as its
 * FNV-1a hash, which the harness checks against the name it asked for. */
void fw_tx_param_value(const fw_app_t *app, bus_frame_t *out)
{
    struct biped_param_value_t v;
    fw_param_t p;
    biped_param_value_init(&v);
    v.pv_counter = (uint8_t)(app->cycle & 0xFFu);
    v.pv_index = app->param_due.index;
    v.pv_count = (uint16_t)fw_params_count();
    v.pv_status = app->param_due.status;
    if (fw_param_at(app->param_due.index, &p)) {
        v.pv_settable = (uint8_t)fw_param_settable(&p);
        v.pv_integer = (uint8_t)fw_param_integer(&p);
        v.pv_name_hash = fw_param_hash(&p);
        v.pv_value = (float)fw_param_get(&app->params, &p);
    }
    memset(out, 0, sizeof(*out));
    seal(out, BIPED_PARAM_VALUE_FRAME_ID, biped_param_value_pack(out->data, &v, BUS_FRAME_MAX_LEN));
}
