/* Base state estimate (docs/estimation.md): leg odometry from the stance
 * feet plus the IMU; the controller never reads plant truth.
 *
 * A supporting foot is taken not to slip: its fixed point (the ankle, or
 * the sole's centre with pivot_on_sole) is latched in the world when it
 * enters support, x carried over through the base, z the known floor's.
 * The base hangs off it through the leg's kinematics at the IMU's pitch;
 * two supporting feet are blended by their measured loads; in flight the
 * IMU's acceleration is integrated. The caller says which feet support
 * (EST_SUPPORT_*); est_contact_from_forces offers a force-based guess with
 * hysteresis.
 *
 * Bad inputs: NaN or out of range is replaced by its last good value and
 * flagged (EST_BAD_* of the cycle); every output is clamped, so the
 * estimate is always finite and bounded. Parameters: EST_PARAM_TABLE.
 * Pure: structs in, structs out.
 */
#ifndef BIPED_CORE_ESTIMATOR_H
#define BIPED_CORE_ESTIMATOR_H

#include "core_util.h"
#include "robot_model.h"

#ifdef __cplusplus
extern "C" {
#endif

enum {
    EST_SUPPORT_NONE = 0,
    EST_SUPPORT_LEFT = 1u << LEG_LEFT,
    EST_SUPPORT_RIGHT = 1u << LEG_RIGHT,
    EST_SUPPORT_BOTH = EST_SUPPORT_LEFT | EST_SUPPORT_RIGHT
};

/* Inputs replaced by their last good value this cycle. */
enum {
    EST_BAD_Q = 1u << 0,          /* a joint angle */
    EST_BAD_QD = 1u << 1,         /* a joint rate */
    EST_BAD_PITCH = 1u << 2,
    EST_BAD_PITCH_RATE = 1u << 3,
    EST_BAD_ACCEL = 1u << 4,      /* the IMU specific force */
    EST_BAD_FORCE = 1u << 5,      /* a foot's vertical force */
    EST_BAD_SUPPORT = 1u << 6     /* support bits outside EST_SUPPORT_BOTH: held */
};

typedef struct {
    real_t q_rad[ROBOT_NUM_JOINTS];      /* measured joint angles, +-pi */
    real_t qd_rad_s[ROBOT_NUM_JOINTS];   /* joint rates, +-50 rad/s */
    real_t pitch_rad;                    /* IMU base pitch, +-pi */
    real_t pitch_rate_rad_s;             /* IMU pitch rate, +-50 rad/s */
    real_t imu_ax_m_s2, imu_az_m_s2;     /* specific force a - g in the base frame (fwd, up), +-300 */
    real_t foot_fz_n[2];                 /* measured vertical foot loads [leg], -500..5000 N */
    unsigned support;                    /* EST_SUPPORT_* */
} est_input_t;

/* The parameter table, one home per number: field, default, unit, range,
 * reason (R: a real, I: an int). est_update takes the parameters as
 * est_params_clamp leaves them (the caller clamps once). */
#define EST_PARAM_TABLE(R, I)                                                                                    \
    R(dt_s, CU_PERIOD_S, "s", 1e-4f, 0.1f, "the control period")                                                 \
    R(sole_rest_z_m, 0.01f, "m", 0.0f, 0.1f, "a supporting sole rests on the unloaded pad, t_pad above the floor") \
    R(pad_compliance_m_per_n, 0.0f, "m/N", 0.0f, 1e-4f, "the pad's modelled sink per newton; 0: rigid")         \
    I(pivot_on_sole, 0, "", 0, 1, "1: the sole's centre is the fixed point, the ankle rides on it")             \
    R(blend_min_n, 1.0f, "N", 0.1f, 100.0f, "a foot's least blend weight: the blend divides by twice it")       \
    R(vel_blend, 0.0f, "", 0.0f, 0.999f, "0: the kinematic velocity; towards 1, more of the integrated IMU")     \
    R(pos_max_m, 1000.0f, "m", 1.0f, 1000.0f, "the base's and the ankles' x held within this")                  \
    R(vel_max_m_s, 10.0f, "m/s", 0.1f, 100.0f, "the base's velocity held within this")                           \
    R(acc_max_m_s2, 300.0f, "m/s2", 1.0f, 1000.0f, "the base's acceleration held within this")

typedef struct {
    robot_model_t model;
    real_t dt_s;                   /* control period, 1e-4..0.1 s */
    /* World height of the plane a supporting rigid sole rests on: the
     * unloaded pad surface, t_pad above the floor (z = 0) under it. 0..0.1 m */
    real_t sole_rest_z_m;
    /* Modelled pad sink per newton of foot load, 0 (rigid: the default) to
     * 1e-4 m/N; the fit to the plant's pad is in docs/estimation.md. */
    real_t pad_compliance_m_per_n;
    /* 0: the stance ankle is fixed in the world. 1: the sole's centre is, and
     * the ankle rides on it at the foot's pitch, so a foot rocking on the pad
     * is not taken for base motion. */
    int pivot_on_sole;
    real_t blend_min_n;            /* floor of a foot's blend weight, 0.1..100 N */
    real_t vel_blend;              /* 0 kinematic velocity .. 0.999 mostly integrated IMU */
    real_t pos_max_m;              /* |base x| and ankle x clamp, 1..1000 m */
    real_t vel_max_m_s;            /* base velocity clamp, 0.1..100 m/s */
    real_t acc_max_m_s2;           /* base acceleration clamp, 1..1000 m/s2 */
} est_params_t;

typedef struct {
    real_t base_x_m, base_z_m, pitch_rad;   /* base CoM (the hip axis), world */
    real_t vx_m_s, vz_m_s, wy_rad_s;
    real_t ax_m_s2, az_m_s2;                /* base acceleration, world, gravity removed */
    real_t ankle_x_m[2], ankle_z_m[2];      /* [leg], world; stance ankles are the latched ones */
    unsigned support;                       /* EST_SUPPORT_* used this cycle */
    unsigned bad_inputs;                    /* EST_BAD_* of this cycle */
} est_output_t;

typedef struct {
    est_output_t out;
    /* The stance points fixed in the world (the ankles, or the soles'
     * centres with pivot_on_sole), valid while their foot supports. */
    real_t latch_x_m[2], latch_z_m[2];
    est_input_t last_good;                  /* substitutes for bad inputs */
} est_t;

void est_params_default(est_params_t *p);
/* Each field of the table within its range (NaN read as 0); returns 1 if
 * one was clamped. */
unsigned est_params_clamp(est_params_t *p);

/* The plant's starting convention: the base at x = 0 with pitch `pitch_rad`
 * and the joints at q_rad (the standing posture), lifted so that the lower
 * sole point rests on the unloaded pad, both feet supporting, at rest. */
void est_init(est_t *e, const est_params_t *p, const real_t q_rad[ROBOT_NUM_JOINTS], real_t pitch_rad);

/* One control cycle with this cycle's measurements. */
void est_update(est_t *e, const est_params_t *p, const est_input_t *in);

const est_output_t *est_output(const est_t *e);

/* A force-based contact guess with hysteresis: a foot is in contact above
 * on_n and leaves contact below off_n (off_n < on_n), so a load hovering
 * near one threshold does not chatter the support between cycles. */
unsigned est_contact_from_forces(unsigned prev_support, const real_t foot_fz_n[2], real_t on_n, real_t off_n);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_CORE_ESTIMATOR_H */
