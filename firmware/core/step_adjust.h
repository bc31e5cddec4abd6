/* Capture-point stepping, beyond the paper (docs/balance.md): the landing
 * place and time re-planned on line from the measured DCM.
 *
 * The gait plan stays the nominal one (gait.h); sa_step rewrites each
 * cycle's reference: every foot carries its offset from its nominal
 * foothold, the base's follows the support foot's, and in single support
 * the landing moves by delta towards the capture point predicted at the
 * touchdown, the support CoP at the sole's edge (0 below a deadband).
 * Where the legs cannot reach that point in time, the swing runs on a
 * faster clock (the landing time); with timing 2 the time is chosen with
 * the place (step_timing.h), and a slower clock holds the gait back. A
 * swing that has landed ends its single support: the gait's clock skips
 * the rest (time_skip_s, which the node adds to the gait time), and so
 * does a double support whose DCM error one plan-timed step cannot
 * capture (n_step 2, capture.h).
 *
 * Parameters: SA_PARAM_TABLE below, their one home. Pure: parameters,
 * state and the nominal reference in, the rewritten reference and state
 * out; exp by a series, no division by a state without a floor.
 */
#ifndef BIPED_CORE_STEP_ADJUST_H
#define BIPED_CORE_STEP_ADJUST_H

#include "core_util.h"
#include "capture.h"
#include "gait.h"
#include "step_timing.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The parameter table (field, default, unit, range, reason), the one home of
 * each number; sa_step and sa_moving take it as sa_params_clamp leaves it
 * (the caller clamps once). R: a real, I: an int. */
#define SA_PARAM_TABLE(R, I)                                                                                         \
    I(enabled, 0, "", 0, 1, "capture-point stepping, beyond the paper (--stepping on)")                              \
    R(omega_rad_s, 4.11f, "rad/s", 1.0f, 10.0f, "sqrt(g / z0): the node's start_walk sets the gait plan's")          \
    R(sole_ahead_m, 0.045f, "m", 0.0f, 0.1f, "c: the support CoP's reach ahead, the sole less its margin")           \
    R(sole_behind_m, 0.045f, "m", 0.0f, 0.1f, "... and behind the ankle")                                            \
    R(step_gain_ahead, 1.0f, "", 0.5f, 2.0f, "ahead, onto the predicted capture point (--step-gain)")                \
    R(step_gain_behind, 1.5f, "", 0.5f, 2.0f, "behind, past it: the swing leg keeps carrying the robot back")        \
    R(deadband_m, 0.02f, "m", 1e-4f, 0.05f, "none below it, all from twice it: an undisturbed walk keeps its steps") \
    R(step_min_m, -0.30f, "m", -1.0f, 1.0f, "a landing from the support ankle, at least: a step back")               \
    R(step_max_m, 0.32f, "m", -1.0f, 1.0f, "... at most: the rear leg's reach, its knee off its stop")               \
    R(long_step_m, 0.1f, "m", 0.0f, 1.0f, "a landing moved further skips its double support")                        \
    I(n_step, 2, "", 1, 2, "2: a landing one plan-timed step cannot capture skips its double support (capture.h)")  \
    R(swing_speed_max_m_s, 1.5f, "m/s", 0.1f, 10.0f, "the swing foot's average speed over its swing")                \
    R(follow_rad_s, 30.0f, "rad/s", 5.0f, 100.0f, "critically damped after its target: settles in a tenth of a swing") \
    R(rate_max_m_s, 3.0f, "m/s", 0.0f, 20.0f, "... this fast at most: the swing impedance follows, the support holds") \
    R(acc_max_m_s2, 60.0f, "m/s2", 0.0f, 1000.0f, "... with this acceleration at most")                              \
    R(freeze_s, 0.05f, "s", 0.0f, 1.0f, "the target held over the swing's last part: the foot is touching down")     \
    R(filter_s, 0.02f, "s", 0.0f, 1.0f, "low pass of the prediction: the DCM's velocity carries the noise")          \
    R(touchdown_lead_s, 0.06f, "s", 0.0f, 0.2f, "the sole meets the pad this long before the plan's end (docs/gait.md)") \
    I(timing, 2, "", 0, 2, "1: land sooner where the legs cannot reach; 2: time and place as one (--step-timing)")   \
    R(time_rate_max, 2.5f, "", 1.0f, 4.0f, "the swing's clock at most this much faster: the impedance follows")      \
    R(time_rate_min, 0.5f, "", 0.2f, 1.0f, "... at least this fast, timing 2: a late landing keeps its swing's height") \
    R(time_rate_slew_per_s, 10.0f, "1/s", 0.0f, 1000.0f, "that rate's change: the swing's velocity stays smooth")    \
    R(swing_height_m, 0.032f, "m", 0.0f, 0.3f, "the swing bump: the node's start_walk sets the gait plan's")         \
    R(swing_com_ratio, 2.0f / 3.0f, "", 0.0f, 1.0f, "the swing mass point, hip to ankle: start_walk sets the gait's") \
    R(dt_s, CU_PERIOD_S, "s", 1e-4f, 0.1f, "the control period: the node's start_walk sets it")

typedef struct {
    int enabled;
    real_t omega_rad_s;        /* w: the plan's sqrt(g / z0) */
    real_t sole_ahead_m;       /* c towards the toe: the support CoP's reach ahead of the ankle */
    real_t sole_behind_m;      /* ... and behind it (towards the heel) */
    real_t step_gain_ahead;    /* the foothold moves by this times the predicted error ahead */
    real_t step_gain_behind;   /* ... and behind */
    real_t deadband_m;         /* no adjustment below this predicted error, all of it from twice it */
    real_t step_min_m;         /* a landing foothold from the support ankle, at least ... */
    real_t step_max_m;         /* ... and at most (the legs' reach) */
    real_t long_step_m;        /* a landing moved by more than this skips its double support */
    int n_step;                /* 2: so does one whose DCM error one step on the plan's time cannot capture */
    real_t swing_speed_max_m_s;    /* the swing foot's average speed over its swing */
    real_t follow_rad_s;       /* the landing offset follows its target as a critically damped pair */
    real_t rate_max_m_s;       /* ... at most this fast */
    real_t acc_max_m_s2;       /* ... with at most this acceleration */
    real_t freeze_s;           /* the target is held over the swing's last freeze_s */
    real_t filter_s;           /* low pass of the predicted error */
    real_t touchdown_lead_s;   /* a swing touches down this long before its planned end */
    int timing;                /* SA_TIMING_*: when the swing lands */
    real_t time_rate_max;      /* the swing's clock at most this much faster */
    real_t time_rate_min;      /* ... and at least this fast (SA_TIMING_ADAPT) */
    real_t time_rate_slew_per_s;   /* how fast that rate may change */
    real_t swing_height_m;     /* the plan's swing bump (gait_plan_t.swing_height_m) */
    real_t swing_com_ratio;    /* the gait's swing mass point, hip to ankle (gait_params_t) */
    real_t dt_s;               /* control period */
    st_params_t st;            /* the landing time's cost (SA_TIMING_ADAPT; step_timing.h) */
} sa_params_t;

/* sa_params_t.timing: the plan's landing time; sooner where the legs
 * cannot reach the capture point by then; or the time and the place
 * chosen as one, sooner or later (step_timing.h). */
enum { SA_TIMING_PLAN = 0, SA_TIMING_SOONER = 1, SA_TIMING_ADAPT = 2 };

typedef struct {
    real_t off_m[2];           /* each foot's offset from its nominal foothold */
    real_t base_off_m;         /* the base reference's offset */
    real_t delta_m;            /* this swing's landing offset, beyond off of the support foot */
    real_t delta_rate_m_s;     /* its rate */
    real_t delta_acc_m_s2;     /* its acceleration this cycle */
    real_t target_m;           /* where it is heading (held over the freeze) */
    real_t xi_err_m;           /* the DCM error this cycle */
    real_t xi_err_land_m;      /* ... predicted at the landing, low-passed */
    real_t phase;              /* the swing's progress 0..1 on its own clock */
    real_t time_rate;          /* r: that clock's rate against the gait's */
    real_t remaining_s;        /* time to its landing at that rate */
    int warped;                /* the swing left the gait's clock this step */
    int landed;                /* it ended early: the gait skips to its double support */
    real_t time_skip_s;        /* gait time skipped so far (held back: negative): added to the node's gait clock */
    int step;                  /* the single support delta belongs to (0: none yet) */
    int swing_leg;             /* its swing leg */
    int limited;               /* delta was cut this cycle (reach, speed or rate) */
    real_t ss_s;               /* the last single support's length */
    int steps_needed;          /* in the last double support: the steps its DCM error needs (capture.h) */
} sa_state_t;

typedef struct {
    real_t base_x_m, base_xd_m_s;   /* the base, estimated */
    int contact[2];                 /* the touchdown detectors [leg] */
} sa_input_t;

void sa_params_default(sa_params_t *p);
/* Each field of the table within its range (NaN read as 0); returns 1 if
 * one was clamped. The order of step_min_m and step_max_m is sa_step's. */
unsigned sa_params_clamp(sa_params_t *p);
void sa_reset(sa_state_t *s);
/* Updates the state from the nominal reference of this cycle and rewrites
 * ref into the adjusted one. Disabled, ref is left as it is. */
void sa_step(const sa_params_t *p, sa_state_t *s, const sa_input_t *in, gait_ref_t *ref);
/* 1 while this step's landing is moved beyond the deadband, re-timed, or
 * about to be (its predicted capture point beyond the deadband). */
int sa_moving(const sa_params_t *p, const sa_state_t *s);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_CORE_STEP_ADJUST_H */
