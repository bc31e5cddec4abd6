/* Standing controller: posture PD plus static gravity compensation from the
 * measured foot wrenches.
 *
 * It is the fallback posture controller of the paper's robot (the walking
 * controller of Eq. 4-7 arrives later). Hip and knee track joint angles.
 * The ankle tracks the shank's pitch in the world (IMU pitch + hip + knee),
 * not the ankle angle: the feet stand on a soft pad whose tilt stiffness
 * (about 115 N.m/rad for both feet) is barely above the toppling stiffness
 * m.g.h of the robot (about 75 N.m/rad), so a joint-space ankle spring in
 * series with the pad leaves almost no margin. Closing the loop on the world
 * pitch puts the pad outside the loop (the ankle strategy).
 * Gravity compensation of hip and knee assumes each foot carries half the
 * weight. It does not use the measured foot wrenches: fed back with the
 * cycle's delay they form a loop through the pad that tipped the feet within
 * 60 ms in the closed-loop runs (docs/control.md).
 */
#ifndef BIPED_CORE_STAND_CTRL_H
#define BIPED_CORE_STAND_CTRL_H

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

typedef struct {
    robot_model_t model;
    real_t q_ref_rad[ROBOT_NUM_JOINTS];
    real_t kp_nm_per_rad;          /* hip, knee: 0..1000 */
    real_t kd_nms_per_rad;         /* hip, knee: 0..100 */
    real_t kp_shank_nm_per_rad;    /* ankle on the shank's world pitch: 0..1000 */
    real_t kd_shank_nms_per_rad;   /* 0..100 */
    real_t kp_ankle_free_nm_per_rad;   /* unloaded foot: joint hold, 0..100 */
    real_t kd_ankle_free_nms_per_rad;  /* 0..2 (the foot's 2.I/T bound) */
    real_t inv_full_load_n;            /* 1 / the foot load at which the world-pitch law takes over */
    real_t tau_max_nm;         /* symmetric saturation of every command */
    int gravity_comp;          /* 0 = pure PD */
} stand_params_t;

typedef struct {
    real_t tau_nm[ROBOT_NUM_JOINTS];
} joint_cmd_t;

void stand_params_default(stand_params_t *p);
void stand_ctrl_step(const stand_params_t *p, const stand_input_t *in, joint_cmd_t *out);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_CORE_STAND_CTRL_H */
