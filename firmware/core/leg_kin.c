#include "leg_kin.h"

/* A link's direction, (-sin, -cos) of its pitch: each pitch's sine and
 * cosine once, shared by the joint and the CoM along that link. */
typedef struct {
    real_t sin_p, cos_p;
} link_dir_t;

static link_dir_t link_dir(real_t pitch_rad)
{
    const link_dir_t d = { real_sin(pitch_rad), real_cos(pitch_rad) };
    return d;
}

static vec2_t along_link(vec2_t from, link_dir_t d, real_t len_m)
{
    vec2_t p = { from.x_m - len_m * d.sin_p, from.z_m - len_m * d.cos_p };
    return p;
}

void leg_kin_forward(const robot_model_t *m, real_t base_pitch_rad,
                     const real_t q_rad[ROBOT_LEG_JOINTS], leg_pose_t *out)
{
    const vec2_t hip = { R(0.0f), R(0.0f) };
    out->thigh_pitch_rad = base_pitch_rad + q_rad[JOINT_HIP];
    out->shank_pitch_rad = out->thigh_pitch_rad + q_rad[JOINT_KNEE];
    out->foot_pitch_rad = out->shank_pitch_rad + q_rad[JOINT_ANKLE];
    const link_dir_t thigh = link_dir(out->thigh_pitch_rad);
    const link_dir_t shank = link_dir(out->shank_pitch_rad);

    out->knee = along_link(hip, thigh, m->thigh_len_m);
    out->ankle = along_link(out->knee, shank, m->shank_len_m);
    out->thigh_com = along_link(hip, thigh, R(0.5f) * m->thigh_len_m);
    out->shank_com = along_link(out->knee, shank, R(0.5f) * m->shank_len_m);
    /* The foot CoM sits half the ankle height below the ankle, along the
     * foot's own vertical axis. */
    out->foot_com = along_link(out->ankle, link_dir(out->foot_pitch_rad), R(0.5f) * m->ankle_height_m);
}
