#include "stand_ctrl.h"

#include "core_util.h"

void stand_params_default(stand_params_t *p)
{
    STAND_PARAM_TABLE(CU_DEFAULT_R, CU_DEFAULT_I)
    /* Derived: the robot model, and the reference from its standing
     * posture (hip, knee, ankle), the same for both legs. */
    static const real_t posture_rad[ROBOT_LEG_JOINTS] = { R(-0.3f), R(0.6f), R(-0.3f) };
    robot_model_default(&p->model);
    for (int leg = 0; leg < 2; ++leg) {
        for (int j = 0; j < ROBOT_LEG_JOINTS; ++j) {
            p->q_ref_rad[leg * ROBOT_LEG_JOINTS + j] = posture_rad[j];
        }
    }
}

#define CU_PARAMS_T stand_params_t
static const cu_real_range_t real_ranges[] = {STAND_PARAM_TABLE(CU_RANGE_R, CU_NO_ROW)};
static const cu_int_range_t int_ranges[] = {STAND_PARAM_TABLE(CU_NO_ROW, CU_RANGE_I)};
#undef CU_PARAMS_T

unsigned stand_params_clamp(stand_params_t *p)
{
    return cu_clamp_ranges(p, real_ranges, CU_COUNT(real_ranges), int_ranges, CU_COUNT(int_ranges), 1u);
}

/* Moment about +y at `about` of a force f applied at `at`. */
static real_t moment_y(vec2_t at, vec2_t about, real_t fx_n, real_t fz_n)
{
    return (at.z_m - about.z_m) * fx_n - (at.x_m - about.x_m) * fz_n;
}

/* Static hip and knee torques for a leg carrying fz_n at its foot: tau_j balances
 * the moments about j of the link weights and of the ankle force (fz_n less the
 * foot's weight). The ankle's own static torque is left to its pitch loop. */
static void leg_static_torques(const robot_model_t *m, const leg_pose_t *pose, real_t fz_n,
                               real_t tau_nm[ROBOT_LEG_JOINTS])
{
    const vec2_t hip = { R(0.0f), R(0.0f) };
    const vec2_t joints[2] = { hip, pose->knee };
    const vec2_t coms[2] = { pose->thigh_com, pose->shank_com };
    const real_t masses[2] = { m->thigh_mass_kg, m->shank_mass_kg };
    const real_t fz_ankle_n = fz_n - m->foot_mass_kg * m->gravity_m_s2;

    for (int j = JOINT_HIP; j <= JOINT_KNEE; ++j) {
        real_t moment = moment_y(pose->ankle, joints[j], R(0.0f), fz_ankle_n);
        for (int i = j; i < 2; ++i) {
            moment += moment_y(coms[i], joints[j], R(0.0f), -masses[i] * m->gravity_m_s2);
        }
        tau_nm[j] = -moment;
    }
    tau_nm[JOINT_ANKLE] = R(0.0f);
}

static real_t total_weight_n(const robot_model_t *m)
{
    return (m->base_mass_kg + R(2.0f) * (m->thigh_mass_kg + m->shank_mass_kg + m->foot_mass_kg)) *
           m->gravity_m_s2;
}

void stand_ctrl_step(const stand_params_t *p, const stand_input_t *in, joint_cmd_t *out)
{
    for (int leg = 0; leg < 2; ++leg) {
        const real_t *q = &in->q_rad[leg * ROBOT_LEG_JOINTS];
        const real_t *qd = &in->qd_rad_s[leg * ROBOT_LEG_JOINTS];
        const real_t *q_ref = &p->q_ref_rad[leg * ROBOT_LEG_JOINTS];
        real_t tau[ROBOT_LEG_JOINTS];

        /* The ankle's reference is the nominal posture's shank pitch with
         * the base upright. A positive ankle torque turns the shank
         * backwards relative to the foot, i.e. lowers its pitch. */
        const real_t shank_pitch_rad = in->base_pitch_rad + q[JOINT_HIP] + q[JOINT_KNEE];
        const real_t shank_rate_rad_s = in->base_pitch_rate_rad_s + qd[JOINT_HIP] + qd[JOINT_KNEE];
        const real_t shank_ref_rad = q_ref[JOINT_HIP] + q_ref[JOINT_KNEE];
        const real_t tau_world = p->kp_shank_nm_per_rad * (shank_pitch_rad - shank_ref_rad) +
                                 p->kd_shank_nms_per_rad * shank_rate_rad_s;
        /* An unloaded foot has nothing to push against: the world-pitch law
         * would only spin it. Below full load the ankle blends towards a
         * soft joint-space hold (gains within the foot's 2.I/T bound). */
        const real_t tau_joint = p->kp_ankle_free_nm_per_rad * (q_ref[JOINT_ANKLE] - q[JOINT_ANKLE]) -
                                 p->kd_ankle_free_nms_per_rad * qd[JOINT_ANKLE];
        const real_t load = real_clamp(in->foot_fz_n[leg] * p->inv_full_load_n, R(0.0f), R(1.0f));
        const real_t tau_ankle = real_clamp(real_sanitize(load * tau_world + (R(1.0f) - load) * tau_joint),
                                            -p->tau_max_nm, p->tau_max_nm);

        real_t tau_ff[ROBOT_LEG_JOINTS] = { R(0.0f), R(0.0f), R(0.0f) };
        if (p->gravity_comp) {
            leg_pose_t pose;
            leg_kin_forward(&p->model, in->base_pitch_rad, q, &pose);
            leg_static_torques(&p->model, &pose, R(0.5f) * total_weight_n(&p->model), tau_ff);
        }
        for (int j = JOINT_HIP; j <= JOINT_KNEE; ++j) {
            tau[j] = tau_ff[j] + p->kp_nm_per_rad * (q_ref[j] - q[j]) - p->kd_nms_per_rad * qd[j];
        }
        tau[JOINT_ANKLE] = tau_ankle;
        for (int j = 0; j < ROBOT_LEG_JOINTS; ++j) {
            out->tau_nm[leg * ROBOT_LEG_JOINTS + j] =
                real_clamp(real_sanitize(tau[j]), -p->tau_max_nm, p->tau_max_nm);
        }
    }
}
