/* Controller node logic: the SYNC master's cycle, frame validation, state
 * machine, watchdog and the glue between bus frames and the pure core.
 *
 * The port (Linux SocketCAN board, or the in-process runner) drives it:
 *   fw_app_begin_cycle()  -> SYNC(k) to send
 *   fw_app_rx()           for every frame received until
 *   fw_app_feedback_complete() or the port's timeout, then
 *   fw_app_end_cycle()    -> command and status frames of cycle k; k++.
 * It never knows which port it runs behind.
 */
#ifndef BIPED_APP_FW_APP_H
#define BIPED_APP_FW_APP_H

#include <stddef.h>
#include <stdint.h>

#include "cmac.h"
#include "estimator.h"
#include "bus_frame.h"
#include "gait.h"
#include "stand_ctrl.h"
#include "step_adjust.h"
#include "walk_ctrl.h"
#include "zmp.h"
#include "zmp_comp.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    FW_STATE_STANDBY = 0,   /* zero torque, waiting for a start */
    FW_STATE_STAND = 1,     /* posture control */
    FW_STATE_SAFE = 2,      /* latched: damping-only torques, see fw_cycle.c */
    FW_STATE_WALK = 3       /* the paper's walking controller (walk_ctrl) */
} fw_state_t;

/* st_gait_phase when not walking. */
#define FW_GAIT_PHASE_NONE 15u

/* Devices whose feedback the controller needs every cycle. */
typedef enum {
    FW_DEV_DRIVE_L = 0, FW_DEV_DRIVE_R, FW_DEV_FT_L, FW_DEV_FT_R, FW_DEV_IMU, FW_DEV_COUNT
} fw_device_t;

/* FW_CMD's authentication: the MAC's bytes on the wire, and the freshness
 * window around the node's cycle (the sender stamps the cycle it last saw
 * in FW_STATUS, later than its previous command's). */
#define FW_KEY_LEN CMAC_KEY_LEN
#define FW_CMD_MAC_OFFSET 11u
#define FW_CMD_MAC_LEN 4u
#define FW_CMD_AUTH_LEN 10u          /* bytes 1..10, which the MAC covers after the 2-byte ID */
#define FW_PARAM_SET_MAC_OFFSET 12u  /* PARAM_SET: the MAC covers bytes 1..11 */
#define FW_AUTH_MAX_LEN 11u          /* the longest of the two */
#define FW_FRESH_PAST_CYCLES 1000u   /* a command may reach the node this late: a busy harness */
#define FW_FRESH_AHEAD_CYCLES 100u   /* stamps ahead of the cycle: several commands in one cycle */

/* Fault bits of FW_STATUS.st_faults: bits 0..4 are the device watchdogs in
 * fw_device_t order. */
#define FW_FAULT_WD(dev)         (1u << (dev))
#define FW_FAULT_COMMANDED_SAFE  (1u << 5)

typedef struct {
    uint16_t rx_unknown;        /* IDs this node does not consume */
    uint16_t rx_bad_len;
    uint16_t rx_bad_crc;
    uint16_t rx_out_of_range;   /* a signal outside its DBC [min|max] */
    uint16_t rx_stale;          /* repeated or out-of-sequence counter */
    uint16_t fb_missed;         /* device feedback absent at the end of a cycle */
    uint16_t cmd_accepted;      /* FW_CMD frames taken */
    /* FW_CMD's authentication (docs/protocol.md, "Authenticated commands"). */
    uint16_t cmd_forged;        /* MAC wrong, or no key provisioned */
    uint16_t cmd_replayed;      /* authentic, freshness not after the last accepted */
    uint16_t cmd_stale;         /* authentic, freshness outside the window around the cycle */
    uint16_t cmd_mac_short;     /* shorter than the frame with its MAC */
} fw_counters_t;

/* The node's own settings: field, default, unit, range, reason (R: a real,
 * U: a count of cycles, I: an int). fw_config_default sets them, fw_app_init
 * holds them to the ranges, param-table prints them. */
#define FW_CONFIG_TABLE(R, U, I)                                                                                 \
    U(watchdog_cycles, 10u, "cycles", 1u, 1000u, "rides over a late frame; SAFE before the robot has moved far")  \
    R(safe_kd_nms_per_rad, 5.0f, "N.m.s/rad", 0.0f, 50.0f, "SAFE's damping of the joints still reporting")      \
    I(autostart, 1, "", 0, 1, "out of STANDBY at cycle 0 by itself; 0: it waits for FW_CMD (--no-autostart)")    \
    I(walk_at_start, 0, "", 0, 1, "what it starts: 0 the posture controller, 1 the walk (--mode stand|walk)")    \
    R(hold_at_s, -1.0f, "s", -1.0f, 1e5f, "test mode: the gait reference frozen at this gait time; < 0: off")    \
    U(walk_settle_cycles, 300u, "cycles", 0u, 60000u, "standing first: the pads loaded before the walk's torques") \
    R(stepping_scuff_phase, 0.5f, "", 0.0f, 1.0f, "with stepping, no landing in a swing's first half: a re-planned step passes low") \
    R(foot.heel_m, 0.05f, "m", FW_FOOT_HEEL_MIN_M, FW_FOOT_HEEL_MAX_M, "the sole behind the ankle (the centred foot)") \
    R(foot.toe_m, 0.05f, "m", FW_FOOT_TOE_MIN_M, FW_FOOT_TOE_MAX_M, "... and ahead of it")                          \
    R(foot.boundary_m, 0.035f, "m", FW_FOOT_BOUNDARY_MIN_M, FW_FOOT_TOE_MAX_M, "x_zmp,b ahead of the ankle, on the sole")

/* The foot's rows' bounds, shared with the options that set them; a sole
 * of heel + toe within FW_FOOT_LEN_*, its boundary FW_FOOT_BOUNDARY_INSET_M
 * inside the toe (fw_options_finish). */
#define FW_FOOT_HEEL_MIN_M 0.0f
#define FW_FOOT_HEEL_MAX_M 0.1f
#define FW_FOOT_TOE_MIN_M 0.03f
#define FW_FOOT_TOE_MAX_M 0.2f
#define FW_FOOT_LEN_MIN_M 0.06f
#define FW_FOOT_LEN_MAX_M 0.25f
#define FW_FOOT_BOUNDARY_MIN_M 0.005f
#define FW_FOOT_BOUNDARY_INSET_M 0.01f

/* Where the node departs from a core module's default: field, value,
 * unit, reason. fw_config_default applies them after the modules' own. */
#define FW_CORE_SETTINGS(R, I)                                                                                   \
    R(gait.t_init_s, 0.7f, "s", "the paper's push window inside the second single support in session time")     \
    R(contact.on_n, 8.0f, "N", "a landing foot loads the pad lightly before the weight comes across")           \
    R(contact.off_n, 3.0f, "N", "... both low for the noise-free plant; raise them with sensor noise")          \
    R(est.pad_compliance_m_per_n, 4.4e-5f, "m/N", "the estimator models the pad's sink under load")             \
    I(est.pivot_on_sole, 1, "", "... and the foot rocking on it")                                              \
    R(est.vel_blend, 0.5f, "", "half the velocity from the IMU: a rocking foot's ripple not repeated by the torques")

/* The foot as one setting of the robot (docs/model.md, "The foot"): the
 * plant is given the same sole by the harness. */
typedef struct {
    real_t heel_m, toe_m;       /* the sole behind and ahead of the ankle */
    real_t boundary_m;          /* x_zmp,b: the ZMP band's front edge ahead of the ankle */
} fw_foot_t;

typedef struct {
    uint32_t watchdog_cycles;   /* consecutive missed cycles that trip SAFE */
    int autostart;              /* out of STANDBY at cycle 0 without FW_CMD */
    int walk_at_start;          /* 1: into WALK once settled; 0: STAND */
    real_t dt_s;                /* control period (the SYNC period) */
    real_t safe_kd_nms_per_rad; /* SAFE law: tau = -kd * qd on fresh joints */
    real_t hold_at_s;           /* at rest there, rates zero: e.g. balancing on one foot */
    /* The robot starts on unloaded pads and sinks into them; the walking
     * controller's torques need loaded feet to react against. */
    uint32_t walk_settle_cycles;
    /* With stepping, walk_ctrl's touchdown_min_phase is at least this. */
    real_t stepping_scuff_phase;
    fw_foot_t foot;
    stand_params_t stand;
    gait_params_t gait;         /* start positions are taken from the estimate */
    gait_contact_params_t contact;
    walk_params_t walk;
    sa_params_t step_adjust;    /* capture-point stepping (off: the paper's fixed footholds) */
    est_params_t est;
    zmp_params_t zmp;
    zc_params_t comp;           /* the ZMP compensator; switched and tuned at run time by FW_CMD */
} fw_config_t;

/* The parameters over the bus (docs/node.md, "Parameters on the bus"). */
typedef struct {
    uint16_t got;               /* PARAM_GET taken */
    uint16_t set;               /* PARAM_SET taken */
    uint16_t refused;           /* PARAM_SET refused (its PARAM_VALUE says why) */
} fw_param_counters_t;

/* An answer to send. A cycle's requests leave one (an authentic SET's
 * before a GET's, a GET's before a forgery's, else the latest), sent at the
 * end of the next cycle: one sporadic frame a cycle (docs/protocol.md). */
typedef struct {
    uint8_t pending;
    uint8_t rank;               /* FW_REPLY_RANK_* */
    uint8_t status;             /* BIPED_PARAM_VALUE_PV_STATUS_* */
    uint16_t index;
} fw_param_reply_t;
enum { FW_REPLY_RANK_UNAUTHENTIC = 0, FW_REPLY_RANK_GET = 1, FW_REPLY_RANK_SET = 2 };

typedef struct {
    uint8_t fresh;              /* feedback of the current cycle accepted */
    uint8_t has_last;
    uint8_t last_counter;
    uint32_t missed_in_row;
} fw_dev_slot_t;

typedef struct {
    fw_config_t cfg;               /* what the node was started with: never written after fw_app_init */
    fw_config_t params;            /* the parameters in force: cfg, then FW_CMD, PARAM_SET, the walk's start */
    uint32_t cycle;
    fw_state_t state;
    uint16_t faults;
    fw_counters_t counters;
    fw_dev_slot_t dev[FW_DEV_COUNT];
    uint32_t last_complete_cycle;  /* last cycle with every device fresh */
    uint8_t cmd_has_last;
    uint8_t cmd_last_counter;
    uint8_t cmd_key_set;           /* without a key, no FW_CMD or PARAM_SET is taken */
    uint8_t auth_has_last;
    uint32_t auth_last_freshness;  /* of the last accepted FW_CMD or PARAM_SET */
    fw_param_counters_t param_counters;
    fw_param_reply_t param_next;   /* the answer this cycle's requests leave */
    fw_param_reply_t param_due;    /* ... and the one this cycle's end sends */
    cmac_key_t cmd_key;            /* never reported anywhere */
    stand_input_t sensors;         /* latest accepted values */
    real_t imu_ax_m_s2, imu_az_m_s2;
    joint_cmd_t tau_cmd;
    /* Walking */
    int est_ready;                 /* the estimator has its first complete feedback */
    int walk_pending;              /* WALK asked for before the estimator was ready */
    int walk_planned;              /* the pending walk's plan is made: it starts next cycle */
    est_t est;
    gait_plan_t plan;
    uint32_t walk_start_cycle;
    gait_ref_t ref;
    walk_roles_t roles;
    gait_contact_t contact[2];
    walk_state_t walk_state;
    sa_state_t sa;
    walk_out_t walk_out;
    zmp_result_t zmp;
    real_t zmp_rel_m;              /* sensed ZMP minus the supporting ankle */
    int support_leg;               /* the supporting (constrained) leg while walking, else -1 */
    zc_state_t zc;
    zc_out_t zc_out;
} fw_app_t;

void fw_config_default(fw_config_t *cfg);
/* cfg->foot into every module that models it: the robot model's copies,
 * the ZMP sensing's sole and the compensator's boundary. */
void fw_config_apply_foot(fw_config_t *cfg);
/* The foot as a whole: a sole that carries the robot (heel + toe within
 * FW_FOOT_LEN_*), its boundary FW_FOOT_BOUNDARY_INSET_M inside the toe. */
enum { FW_FOOT_OK = 0, FW_FOOT_BAD_LENGTH = 1, FW_FOOT_BAD_BOUNDARY = 2 };
int fw_foot_rule(const fw_foot_t *f);
void fw_app_init(fw_app_t *app, const fw_config_t *cfg);
/* Provisions FW_CMD's AES-128 key (the ports read it from --key FILE). */
void fw_app_set_key(fw_app_t *app, const uint8_t key[FW_KEY_LEN]);
void fw_app_begin_cycle(fw_app_t *app, bus_frame_t *sync_out);
void fw_app_rx(fw_app_t *app, const bus_frame_t *frame);
int fw_app_feedback_complete(const fw_app_t *app);
/* In SAFE, the cycles every device has been silent for (the least of their
 * missed runs), else 0. A lockstep port exits FW_EXIT_DEVICES_LOST at twice the
 * watchdog's cycles: SAFE has latched, and nobody is left on the bus to answer. */
uint32_t fw_app_silent_cycles(const fw_app_t *app);
#define FW_EXIT_DEVICES_LOST 5
/* Frames fw_app_end_cycle writes: LEG_CMD_L, LEG_CMD_R, FW_STATUS, and a
 * PARAM_VALUE in the cycle after a PARAM_GET or PARAM_SET. */
#define FW_APP_MAX_TX 4u
/* Returns the number of frames written to out (0 if max_frames is too small). */
size_t fw_app_end_cycle(fw_app_t *app, bus_frame_t *out, size_t max_frames);
/* The counters and state as JSON object members (no braces), for the
 * host ports' --stats file. Returns what snprintf returns. */
int fw_app_format_stats(const fw_app_t *app, char *buf, size_t len);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_APP_FW_APP_H */
