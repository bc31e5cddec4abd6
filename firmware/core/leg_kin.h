/* Planar leg kinematics relative to the hip.
 *
 * Frame: x forward, z up, pitch positive about +y, so a link of pitch th
 * points "down the link" along (-sin th, -cos th). Link pitches are
 * cumulative: thigh = base + q_hip, shank = thigh + q_knee,
 * foot = shank + q_ankle.
 */
#ifndef BIPED_CORE_LEG_KIN_H
#define BIPED_CORE_LEG_KIN_H

#include "robot_model.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    real_t x_m, z_m;
} vec2_t;

typedef struct {
    vec2_t knee, ankle;              /* joint positions relative to the hip */
    vec2_t thigh_com, shank_com, foot_com;
    real_t thigh_pitch_rad, shank_pitch_rad, foot_pitch_rad;
} leg_pose_t;

void leg_kin_forward(const robot_model_t *m, real_t base_pitch_rad,
                     const real_t q_rad[ROBOT_LEG_JOINTS], leg_pose_t *out);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_CORE_LEG_KIN_H */
