/* Standing controller: posture PD plus static gravity compensation.
 *
 * It is the fallback posture controller of the paper's robot (the walking
 * controller of Eq. 4-7 arrives later). Hip and knee track joint angles.
 * The ankle tracks the shank's pitch in the world (IMU pitch + hip + knee),
 * not the ankle angle: the feet stand on a soft pad whose tilt stiffness is
 * barely above the robot's toppling stiffness m.g.h, so a joint-space ankle
 * spring in series with the pad leaves almost no margin. Closing the loop
 * on the world pitch puts the pad outside the loop (the ankle strategy).
 * Gravity compensation of hip and knee assumes each foot carries half the
 * weight. It does not use the measured foot wrenches: fed back with the
 * cycle's delay they form a loop through the pad that tips the feet
 * (docs/control.md).
 *
 * Parameters: STAND_PARAM_TABLE below, their one home; stand_ctrl_step
 * takes them as stand_params_clamp leaves them (the caller clamps once).
 * Pure: parameters and inputs in, torques out.
 */
#ifndef BIPED_CORE_STAND_CTRL_H
#define BIPED_CORE_STAND_CTRL_H

#include "core_util.h"
#include "leg_kin.h"
#include "robot_model.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    real_t q_rad[ROBOT_NUM_JOINTS];
    real_t qd_rad_s[ROBOT_NUM_JOINTS];
    real_t base_pitch_rad;
    real_t base_pitch_rate_rad_s;
    /* Ground on foot at the ankle, world frame: [leg] */
    real_t foot_fx_n[2], foot_fz_n[2], foot_my_nm[2];
} stand_input_t;

/* The parameter table, one home per number: field, default, unit, range,
 * reason (R: a real, I: an int). stand_params_default and stand_ctrl_step
 * read it; model and q_ref_rad (the standing posture) are derived. */
#define STAND_PARAM_TABLE(R, I)                                                                                        \
    R(kp_nm_per_rad, 300.0f, "N.m/rad", 0.0f, 1000.0f, "hip and knee: the PD to the standing posture")                 \
    R(kd_nms_per_rad, 5.0f, "N.m.s/rad", 0.0f, 100.0f, "... far below 2 I / T of the links they move")                 \
    R(kp_shank_nm_per_rad, 300.0f, "N.m/rad", 0.0f, 1000.0f, "the ankle on the shank's world pitch: the pad outside")  \
    R(kd_shank_nms_per_rad, 20.0f, "N.m.s/rad", 0.0f, 100.0f, "... on its world rate, not the light foot's")           \
    R(kp_ankle_free_nm_per_rad, 20.0f, "N.m/rad", 0.0f, 100.0f, "an unloaded foot: a soft joint-space hold")           \
    R(kd_ankle_free_nms_per_rad, 0.5f, "N.m.s/rad", 0.0f, 2.0f, "... within the foot's 2 I / T bound")                 \
    R(inv_full_load_n, 1.0f / 40.0f, "1/N", 0.0f, 1.0f, "1 / the foot load from which the world-pitch law acts alone") \
    R(tau_max_nm, 50.0f, "N.m", 0.0f, 500.0f, "every command's symmetric saturation")                                  \
    I(gravity_comp, 1, "", 0, 1, "hip and knee carry the nominal half weight; 0: pure PD")

typedef struct {
    robot_model_t model;
    real_t q_ref_rad[ROBOT_NUM_JOINTS];
    real_t kp_nm_per_rad;          /* hip, knee */
    real_t kd_nms_per_rad;         /* hip, knee */
    real_t kp_shank_nm_per_rad;    /* ankle on the shank's world pitch */
    real_t kd_shank_nms_per_rad;
    real_t kp_ankle_free_nm_per_rad;   /* unloaded foot: joint hold */
    real_t kd_ankle_free_nms_per_rad;
    real_t inv_full_load_n;            /* 1 / the foot load at which the world-pitch law takes over */
    real_t tau_max_nm;         /* symmetric saturation of every command */
    int gravity_comp;          /* 0 = pure PD */
} stand_params_t;

typedef struct {
    real_t tau_nm[ROBOT_NUM_JOINTS];
} joint_cmd_t;

void stand_params_default(stand_params_t *p);
/* Each field of the table within its range (NaN read as 0); returns 1 if
 * one was clamped. */
unsigned stand_params_clamp(stand_params_t *p);
void stand_ctrl_step(const stand_params_t *p, const stand_input_t *in, joint_cmd_t *out);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_CORE_STAND_CTRL_H */
