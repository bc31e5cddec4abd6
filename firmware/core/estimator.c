#include "estimator.h"

#include "core_util.h"
#include "leg_kin.h"

/* Beyond these a sample is a sensor fault: no narrower than the bus frames'
 * ranges (protocol/biped.dbc), so a good sample is never rejected, and narrow
 * enough that every product below stays small. */
#define EST_ANGLE_MAX_RAD R(3.2f)
#define EST_RATE_MAX_RAD_S R(50.0f)
#define EST_ACCEL_MAX_M_S2 R(300.0f)
#define EST_FZ_MIN_N R(-500.0f)
#define EST_FZ_MAX_N R(5000.0f)
/* A base height outside this is an estimate gone wrong; bounding it keeps
 * it representable. */
#define EST_Z_MIN_M R(-1.0f)
#define EST_Z_MAX_M R(2.0f)

void est_params_default(est_params_t *p)
{
    EST_PARAM_TABLE(CU_DEFAULT_R, CU_DEFAULT_I)
    robot_model_default(&p->model);
}

#define CU_PARAMS_T est_params_t
static const cu_real_range_t real_ranges[] = {EST_PARAM_TABLE(CU_RANGE_R, CU_NO_ROW)};
static const cu_int_range_t int_ranges[] = {EST_PARAM_TABLE(CU_NO_ROW, CU_RANGE_I)};
#undef CU_PARAMS_T

unsigned est_params_clamp(est_params_t *p)
{
    return cu_clamp_ranges(p, real_ranges, CU_COUNT(real_ranges), int_ranges, CU_COUNT(int_ranges), 1u);
}

typedef struct {
    real_t x, z;
} v2_t;

/* One leg relative to the hip (the base CoM): the stance point (the ankle, or
 * the sole's centre with pivot_on_sole), its velocity relative to the base's
 * translation, and the ankle-to-point offset. */
typedef struct {
    v2_t point, point_v, ankle_to_point;
} leg_rel_t;

static leg_rel_t leg_relative(const robot_model_t *m, int pivot_on_sole, real_t pitch, real_t wy,
                              const real_t q[ROBOT_LEG_JOINTS], const real_t qd[ROBOT_LEG_JOINTS])
{
    leg_pose_t pose;
    leg_rel_t r;
    leg_kin_forward(m, pitch, q, &pose);
    /* A point at r from an axis turning at w about +y moves at w x r =
     * (w r_z, -w r_x). The thigh turns about the hip (at the origin), the
     * shank about the knee, the foot about the ankle. */
    const real_t w_thigh = wy + qd[JOINT_HIP];
    const real_t w_shank = w_thigh + qd[JOINT_KNEE];
    const real_t w_foot = w_shank + qd[JOINT_ANKLE];
    const v2_t shank = { pose.ankle.x_m - pose.knee.x_m, pose.ankle.z_m - pose.knee.z_m };
    v2_t o = { R(0.0f), R(0.0f) };
    if (pivot_on_sole) {
        /* The sole's centre in the foot frame: (toe - heel) / 2 forward,
         * the ankle height down; fwd = (cos, -sin), up = (sin, cos). */
        const real_t a = R(0.5f) * (m->sole_toe_m - m->sole_heel_m);
        const real_t b = -m->ankle_height_m;
        const real_t sf = real_sin(pose.foot_pitch_rad), cf = real_cos(pose.foot_pitch_rad);
        o.x = a * cf + b * sf;
        o.z = -a * sf + b * cf;
    }
    r.ankle_to_point = o;
    r.point.x = pose.ankle.x_m + o.x;
    r.point.z = pose.ankle.z_m + o.z;
    r.point_v.x = w_thigh * pose.knee.z_m + w_shank * shank.z + w_foot * o.z;
    r.point_v.z = -w_thigh * pose.knee.x_m - w_shank * shank.x - w_foot * o.x;
    return r;
}

/* x if it is a number within [lo, hi] (NaN fails both comparisons), else
 * the last good value, with the fault recorded. */
static real_t take(real_t x, real_t lo, real_t hi, real_t *last, unsigned *bad, unsigned bit)
{
    if (x >= lo && x <= hi) {
        *last = x;
        return x;
    }
    *bad |= bit;
    return *last;
}

/* The parameters as this cycle uses them: each within its range. */
typedef struct {
    real_t dt, pos_max, vel_max, acc_max, compliance, blend_min, alpha, rest_z;
} est_limits_t;

static est_limits_t est_limits(const est_params_t *p)
{
    return (est_limits_t){
        .dt = p->dt_s, .pos_max = p->pos_max_m, .vel_max = p->vel_max_m_s, .acc_max = p->acc_max_m_s2,
        .compliance = p->pad_compliance_m_per_n, .blend_min = p->blend_min_n, .alpha = p->vel_blend,
        .rest_z = p->sole_rest_z_m,
    };
}

void est_init(est_t *e, const est_params_t *p, const real_t q_rad[ROBOT_NUM_JOINTS], real_t pitch_rad)
{
    const robot_model_t *m = &p->model;
    const real_t pitch = (pitch_rad >= -EST_ANGLE_MAX_RAD && pitch_rad <= EST_ANGLE_MAX_RAD) ? pitch_rad : R(0.0f);
    const real_t g = m->gravity_m_s2;
    est_input_t *lg = &e->last_good;
    leg_pose_t pose[2];

    for (int j = 0; j < ROBOT_NUM_JOINTS; ++j) {
        const real_t q = q_rad[j];
        lg->q_rad[j] = (q >= -EST_ANGLE_MAX_RAD && q <= EST_ANGLE_MAX_RAD) ? q : R(0.0f);
        lg->qd_rad_s[j] = R(0.0f);
    }
    lg->pitch_rad = pitch;
    lg->pitch_rate_rad_s = R(0.0f);
    /* At rest the IMU reads the reaction to gravity, (0, g) in the world,
     * in its own frame: fwd = (cos, -sin), up = (sin, cos). */
    lg->imu_ax_m_s2 = -g * real_sin(pitch);
    lg->imu_az_m_s2 = g * real_cos(pitch);
    lg->support = EST_SUPPORT_BOTH;

    /* The plant's placement: the base at the origin, then the robot lifted
     * until its lowest heel or toe rests on the unloaded pad. */
    real_t lowest = R(0.0f);
    for (int leg = 0; leg < 2; ++leg) {
        leg_kin_forward(m, pitch, &lg->q_rad[leg * ROBOT_LEG_JOINTS], &pose[leg]);
        const real_t s = real_sin(pose[leg].foot_pitch_rad);
        const real_t c = real_cos(pose[leg].foot_pitch_rad);
        /* A point (a fwd, b up) of the foot frame is b cos - a sin above the ankle. */
        const real_t heel_z = pose[leg].ankle.z_m + m->sole_heel_m * s - m->ankle_height_m * c;
        const real_t toe_z = pose[leg].ankle.z_m - m->sole_toe_m * s - m->ankle_height_m * c;
        const real_t low = heel_z < toe_z ? heel_z : toe_z;
        if (leg == 0 || low < lowest) {
            lowest = low;
        }
    }
    /* The robot starts at rest carrying its weight on both feet. */
    const real_t weight = (m->base_mass_kg + R(2.0f) * (m->thigh_mass_kg + m->shank_mass_kg + m->foot_mass_kg)) * g;
    lg->foot_fz_n[LEG_LEFT] = lg->foot_fz_n[LEG_RIGHT] = R(0.5f) * weight;

    est_output_t *o = &e->out;
    o->base_x_m = R(0.0f);
    o->base_z_m = real_clamp(est_limits(p).rest_z - lowest, EST_Z_MIN_M, EST_Z_MAX_M);
    o->pitch_rad = pitch;
    o->vx_m_s = o->vz_m_s = o->wy_rad_s = R(0.0f);
    o->ax_m_s2 = o->az_m_s2 = R(0.0f);
    for (int leg = 0; leg < 2; ++leg) {
        /* Both feet are latched where the posture puts them: they are the
         * stance points of the first cycles. */
        const leg_rel_t r = leg_relative(m, p->pivot_on_sole, pitch, R(0.0f), &lg->q_rad[leg * ROBOT_LEG_JOINTS],
                                         &lg->qd_rad_s[leg * ROBOT_LEG_JOINTS]);
        e->latch_x_m[leg] = o->base_x_m + r.point.x;
        e->latch_z_m[leg] = o->base_z_m + r.point.z;
        o->ankle_x_m[leg] = o->base_x_m + pose[leg].ankle.x_m;
        o->ankle_z_m[leg] = o->base_z_m + pose[leg].ankle.z_m;
    }
    o->support = EST_SUPPORT_BOTH;
    o->bad_inputs = 0u;
}

/* One cycle's inputs, each bad one replaced by its last good value. */
typedef struct {
    real_t q[ROBOT_NUM_JOINTS], qd[ROBOT_NUM_JOINTS], fz[2];
    real_t pitch, wy, ax_b, az_b;
    unsigned support;
} est_sample_t;

static unsigned take_inputs(est_t *e, const est_input_t *in, est_sample_t *x)
{
    est_input_t *lg = &e->last_good;
    unsigned bad = 0u;
    for (int j = 0; j < ROBOT_NUM_JOINTS; ++j) {
        x->q[j] = take(in->q_rad[j], -EST_ANGLE_MAX_RAD, EST_ANGLE_MAX_RAD, &lg->q_rad[j], &bad, EST_BAD_Q);
        x->qd[j] = take(in->qd_rad_s[j], -EST_RATE_MAX_RAD_S, EST_RATE_MAX_RAD_S, &lg->qd_rad_s[j], &bad,
                        EST_BAD_QD);
    }
    x->pitch = take(in->pitch_rad, -EST_ANGLE_MAX_RAD, EST_ANGLE_MAX_RAD, &lg->pitch_rad, &bad, EST_BAD_PITCH);
    x->wy = take(in->pitch_rate_rad_s, -EST_RATE_MAX_RAD_S, EST_RATE_MAX_RAD_S, &lg->pitch_rate_rad_s, &bad,
                 EST_BAD_PITCH_RATE);
    x->ax_b = take(in->imu_ax_m_s2, -EST_ACCEL_MAX_M_S2, EST_ACCEL_MAX_M_S2, &lg->imu_ax_m_s2, &bad, EST_BAD_ACCEL);
    x->az_b = take(in->imu_az_m_s2, -EST_ACCEL_MAX_M_S2, EST_ACCEL_MAX_M_S2, &lg->imu_az_m_s2, &bad, EST_BAD_ACCEL);
    for (int leg = 0; leg < 2; ++leg) {
        x->fz[leg] = take(in->foot_fz_n[leg], EST_FZ_MIN_N, EST_FZ_MAX_N, &lg->foot_fz_n[leg], &bad, EST_BAD_FORCE);
    }
    x->support = in->support;
    if (x->support > EST_SUPPORT_BOTH) {
        x->support = e->out.support;
        bad |= EST_BAD_SUPPORT;
    }
    return bad;
}

/* A foot entering support is latched where the base, predicted one cycle
 * on, puts it through this cycle's kinematics; its height is the floor's (a
 * rigid flat sole on the pad's surface). */
static void latch_stance_points(est_t *e, const est_params_t *p, const est_limits_t *l, const leg_rel_t rel[2],
                                unsigned support)
{
    const est_output_t *o = &e->out;
    const real_t pred_x = o->base_x_m + o->vx_m_s * l->dt;
    const real_t point_rest_z = p->pivot_on_sole ? l->rest_z : l->rest_z + p->model.ankle_height_m;
    for (int leg = 0; leg < 2; ++leg) {
        const unsigned bit = 1u << leg;
        if ((support & bit) && !(o->support & bit)) {
            e->latch_x_m[leg] = real_clamp(pred_x + rel[leg].point.x, -l->pos_max, l->pos_max);
            e->latch_z_m[leg] = point_rest_z;
        }
    }
}

/* The base's position and kinematic velocity: each stance foot's opinion,
 * weighted by its load, its point sunk into the pad by the modelled
 * compliance; in flight, the IMU alone from the last estimate. */
typedef struct {
    real_t x, z, vx_kin, vz_kin;
} est_base_t;

static est_base_t base_from_feet(const est_t *e, const est_limits_t *l, const est_sample_t *x, const leg_rel_t rel[2],
                                 real_t ax, real_t az)
{
    const est_output_t *o = &e->out;
    est_base_t b;
    if (x->support == EST_SUPPORT_NONE) {
        const real_t vx = o->vx_m_s + ax * l->dt;
        const real_t vz = o->vz_m_s + az * l->dt;
        b.vx_kin = vx;
        b.vz_kin = vz;
        b.x = o->base_x_m + vx * l->dt;
        b.z = o->base_z_m + vz * l->dt;
        return b;
    }
    real_t w[2], fbx[2], fbz[2];
    for (int leg = 0; leg < 2; ++leg) {
        const real_t load = real_clamp(x->fz[leg], R(0.0f), EST_FZ_MAX_N);
        w[leg] = (x->support & (1u << leg)) ? real_clamp(x->fz[leg], l->blend_min, EST_FZ_MAX_N) : R(0.0f);
        fbx[leg] = e->latch_x_m[leg] - rel[leg].point.x;
        fbz[leg] = e->latch_z_m[leg] - l->compliance * load - rel[leg].point.z;
    }
    /* The share of the right foot: 0 or 1 in single support, else its
     * load over both (the sum is at least 2 blend_min > 0). */
    real_t share_r;
    if (x->support == EST_SUPPORT_LEFT) {
        share_r = R(0.0f);
    } else if (x->support == EST_SUPPORT_RIGHT) {
        share_r = R(1.0f);
    } else {
        share_r = w[LEG_RIGHT] / (w[LEG_LEFT] + w[LEG_RIGHT]);
    }
    const real_t share_l = R(1.0f) - share_r;
    /* Blended as left + share * (right - left), so that one foot alone
     * gives exactly its own estimate. */
    b.x = fbx[LEG_LEFT] + share_r * (fbx[LEG_RIGHT] - fbx[LEG_LEFT]);
    b.z = fbz[LEG_LEFT] + share_r * (fbz[LEG_RIGHT] - fbz[LEG_LEFT]);
    /* A fixed stance point: the base moves opposite to the point's motion
     * relative to it. */
    b.vx_kin = -(share_l * rel[LEG_LEFT].point_v.x + share_r * rel[LEG_RIGHT].point_v.x);
    b.vz_kin = -(share_l * rel[LEG_LEFT].point_v.z + share_r * rel[LEG_RIGHT].point_v.z);
    return b;
}

/* A stance ankle is its own latched point less the ankle-to-point offset
 * (in double support each keeps its own, not the blend's compromise); a
 * swing ankle is where its leg puts it from the base. */
static void ankles(est_t *e, const est_limits_t *l, const est_sample_t *x, const leg_rel_t rel[2])
{
    est_output_t *o = &e->out;
    for (int leg = 0; leg < 2; ++leg) {
        if (x->support & (1u << leg)) {
            o->ankle_x_m[leg] = e->latch_x_m[leg] - rel[leg].ankle_to_point.x;
            o->ankle_z_m[leg] = e->latch_z_m[leg] - l->compliance * real_clamp(x->fz[leg], R(0.0f), EST_FZ_MAX_N) -
                                rel[leg].ankle_to_point.z;
        } else {
            o->ankle_x_m[leg] = real_clamp(o->base_x_m + rel[leg].point.x - rel[leg].ankle_to_point.x,
                                           -l->pos_max, l->pos_max);
            o->ankle_z_m[leg] = real_clamp(o->base_z_m + rel[leg].point.z - rel[leg].ankle_to_point.z,
                                           EST_Z_MIN_M, EST_Z_MAX_M);
        }
    }
}

void est_update(est_t *e, const est_params_t *p, const est_input_t *in)
{
    const robot_model_t *m = &p->model;
    est_output_t *o = &e->out;
    const est_limits_t l = est_limits(p);
    est_sample_t x;
    const unsigned bad = take_inputs(e, in, &x);

    /* The specific force a - g, base frame (fwd, up), rotated into the
     * world (fwd = (cos, -sin), up = (sin, cos)), plus g. */
    const real_t s = real_sin(x.pitch), c = real_cos(x.pitch);
    const real_t ax = real_clamp(x.ax_b * c + x.az_b * s, -l.acc_max, l.acc_max);
    const real_t az = real_clamp(-x.ax_b * s + x.az_b * c - m->gravity_m_s2, -l.acc_max, l.acc_max);

    leg_rel_t rel[2];    /* the legs relative to the base */
    for (int leg = 0; leg < 2; ++leg) {
        rel[leg] = leg_relative(m, p->pivot_on_sole, x.pitch, x.wy, &x.q[leg * ROBOT_LEG_JOINTS],
                                &x.qd[leg * ROBOT_LEG_JOINTS]);
    }
    latch_stance_points(e, p, &l, rel, x.support);
    const est_base_t b = base_from_feet(e, &l, &x, rel, ax, az);

    /* Complementary filter: alpha = 0 is the kinematic velocity as is; a
     * larger alpha trusts the integrated IMU over short times and the
     * kinematics over long ones (time constant dt alpha / (1 - alpha)). */
    const real_t vx = l.alpha * (o->vx_m_s + ax * l.dt) + (R(1.0f) - l.alpha) * b.vx_kin;
    const real_t vz = l.alpha * (o->vz_m_s + az * l.dt) + (R(1.0f) - l.alpha) * b.vz_kin;
    o->base_x_m = real_clamp(b.x, -l.pos_max, l.pos_max);
    o->base_z_m = real_clamp(b.z, EST_Z_MIN_M, EST_Z_MAX_M);
    o->pitch_rad = x.pitch;
    o->vx_m_s = real_clamp(vx, -l.vel_max, l.vel_max);
    o->vz_m_s = real_clamp(vz, -l.vel_max, l.vel_max);
    o->wy_rad_s = x.wy;
    o->ax_m_s2 = ax;
    o->az_m_s2 = az;
    ankles(e, &l, &x, rel);
    o->support = x.support;
    o->bad_inputs = bad;
    e->last_good.support = x.support;
}

const est_output_t *est_output(const est_t *e)
{
    return &e->out;
}

unsigned est_contact_from_forces(unsigned prev_support, const real_t foot_fz_n[2], real_t on_n, real_t off_n)
{
    const real_t on = real_sanitize(on_n);
    const real_t off_raw = real_sanitize(off_n);
    const real_t off = off_raw < on ? off_raw : on;
    unsigned support = EST_SUPPORT_NONE;
    for (int leg = 0; leg < 2; ++leg) {
        const unsigned bit = 1u << leg;
        /* A NaN load fails both comparisons: the foot is taken as unloaded. */
        const real_t f = foot_fz_n[leg];
        if ((prev_support & bit) ? (f >= off) : (f > on)) {
            support |= bit;
        }
    }
    return support;
}
