/* Gait planner (docs/gait.md): the step schedule, the GCIPM base
 * trajectory, the swing feet's paths, and the touchdown detector.
 *
 * gait_plan solves a walk once from gait_params_t, clamped to the table
 * below (GAIT_PLAN_CLAMPED says so; GAIT_PLAN_SINGULAR a floored solve);
 * gait_plan_prepare and gait_plan_place do the same in two parts, the
 * second once the robot's standing place is known. gait_eval then gives the
 * reference at any gait time t (0 when the walk starts; NaN and t < 0
 * read as 0): the segment, the base's x, z and pitch with their rates and
 * accelerations (x is C2 over the whole walk), both feet, and the swing
 * leg's mass point with the forcing u it puts on the base's pendulum.
 * The right foot swings first; the last step closes beside the other foot.
 *
 * gait_eval holds no state, calls no transcendental function and divides
 * by nothing that depends on t; the plan's series is exact to float for
 * every parameter in range. gait_contact_update is the touchdown detector:
 * a debounced threshold with hysteresis on one foot's measured load.
 * Pure: structs in, structs out.
 */
#ifndef BIPED_CORE_GAIT_H
#define BIPED_CORE_GAIT_H

#include "core_util.h"
#include "robot_model.h"

#ifdef __cplusplus
extern "C" {
#endif

#define GAIT_MAX_STEPS 1000
#define GAIT_NCOEF 24       /* power-series terms of a single support's base path */
#define GAIT_UCOEF 10       /* U(c): degree 9 */

enum { GAIT_PHASE_DS = 0, GAIT_PHASE_SS = 1 };

/* Finer than the phase: which double support. */
enum {
    GAIT_SEG_INIT = 0,    /* initial double support */
    GAIT_SEG_SS = 1,
    GAIT_SEG_DS = 2,      /* between two steps */
    GAIT_SEG_FINAL = 3,   /* final double support */
    GAIT_SEG_DONE = 4     /* at rest after the last step */
};

/* Support feet as bits, 1 << LEG_LEFT and 1 << LEG_RIGHT: the estimator's
 * EST_SUPPORT_* convention, so a plan's support can be handed over as is. */
enum {
    GAIT_SUPPORT_LEFT = 1u << LEG_LEFT,
    GAIT_SUPPORT_RIGHT = 1u << LEG_RIGHT,
    GAIT_SUPPORT_BOTH = GAIT_SUPPORT_LEFT | GAIT_SUPPORT_RIGHT
};

/* gait_plan's result bits. */
enum { GAIT_PLAN_CLAMPED = 1, GAIT_PLAN_SINGULAR = 2 };

/* The parameter table; gait_plan clamps to its ranges in row order (GAIT_PLAN_CLAMPED).
 * R: a real, I: an int, D: a real derived from the robot model by gait_params_default
 * (its range only), P: where the robot stands, which gait_plan_place takes as it is. */
#define GAIT_PARAM_TABLE(R, I, D, P)                                                                                \
    R(t_init_s, 1.0f, "s", 0.2f, 3.0f, "the initial double support: lowers the base gently to z0")              \
    R(t_ss_s, 0.55f, "s", 0.2f, 1.0f, "a single support: the second holds the paper's 1.8-2.0 s push")          \
    R(t_ds_s, 0.10f, "s", 0.02f, 0.5f, "a double support between steps")                                        \
    R(t_final_s, 1.0f, "s", 0.2f, 3.0f, "the final double support, to rest")                                    \
    I(n_steps, 12, "", 0, GAIT_MAX_STEPS, "the walk's steps")                                                    \
    R(step_len_m, 0.12f, "m", 0.0f, 0.3f, "a step's length")                                                     \
    R(base_z_m, 0.58f, "m", 0.4f, 0.7f, "z0: the base's height while walking, knees bent")                      \
    R(clearance_m, 0.03f, "m", 0.0f, 0.2f, "the sole above the pad at mid swing")                               \
    R(pad_thickness_m, 0.01f, "m", 0.0f, 0.05f, "t_pad")                                                         \
    R(touchdown_depth_m, 0.002f, "m", 0.0f, 0.05f, "a landing planned into the pad (and never deeper than it)")  \
    D(ankle_height_m, "m", 0.0f, 0.2f, "the robot model's")                                                      \
    D(base_mass_kg, "kg", 1.0f, 50.0f, "m0: the base with the supporting leg")                                   \
    D(swing_mass_kg, "kg", 0.0f, 50.0f, "m_s: the swing leg (0 gives the plain LIPM)")                           \
    D(swing_com_ratio, "", 0.0f, 1.0f, "the swing leg's CoM along the hip-ankle line")                           \
    D(swing_com_dx_m, "m", -0.1f, 0.1f, "... ahead of the line: the knee's bend")                                \
    D(swing_com_dz_m, "m", -0.1f, 0.1f, "... below it: the foot's CoM")                                          \
    D(gravity_m_s2, "m/s2", 1.0f, 20.0f, "the robot model's")                                                     \
    P(base_z_start_m, 0.62f, "m", "the base's height at t = 0, standing")                                       \
    P(base_x_start_m, 0.0f, "m", "the base's x at t = 0")                                                       \
    P(foot_x_start_m, 0.0f, "m", "both ankles' x at t = 0")

typedef struct {
    real_t t_init_s, t_ss_s, t_ds_s, t_final_s;
    int n_steps;
    real_t step_len_m;
    real_t base_z_m;          /* z0, base height above the ground while walking */
    real_t base_z_start_m;    /* base height at t = 0 (standing) */
    real_t base_x_start_m;    /* base x at t = 0 */
    real_t foot_x_start_m;    /* both ankles' x at t = 0 */
    real_t clearance_m;       /* sole above the pad surface at mid swing */
    real_t touchdown_depth_m; /* planned touchdown below the pad surface */
    real_t pad_thickness_m;
    real_t ankle_height_m;
    real_t base_mass_kg;      /* m0: base and support leg */
    real_t swing_mass_kg;     /* m_s; 0 gives the plain LIPM */
    real_t swing_com_ratio;   /* 0..1, hip to ankle */
    real_t swing_com_dx_m;    /* ahead of the hip-ankle line (the knee's bend), -0.1..0.1 */
    real_t swing_com_dz_m;    /* below the line's point (the foot's CoM), -0.1..0.1 */
    real_t gravity_m_s2;
} gait_params_t;

/* One kind of single support, relative to its support ankle p. */
typedef struct {
    real_t y[GAIT_NCOEF];            /* x - p as a power series in c */
    real_t start[3], end[3];         /* (x - p, v, a) at c = -1 and c = +1 */
    real_t swing_from_m, swing_to_m; /* lift-off and landing x, relative to p */
} gait_ss_plan_t;

enum { GAIT_SS_FIRST = 0, GAIT_SS_MIDDLE = 1, GAIT_SS_LAST = 2 };

/* A single support's solve short of its two boundary values, which for the
 * first and last steps depend on where the robot stands: the homogeneous
 * series, the forced part, and the conditions applied to each. */
typedef struct {
    real_t ch[GAIT_NCOEF], sh[GAIT_NCOEF], pz[GAIT_NCOEF];
    real_t a00, a01, a10, a11;       /* the conditions on ch and sh */
    real_t pz0, pz1;                 /* ... and on pz */
    real_t swing_from_m, swing_to_m;
} gait_ss_prep_t;

typedef struct {
    gait_params_t p;            /* as clamped */
    real_t omega_rad_s;         /* w = sqrt(g / z0) */
    real_t k_u;                 /* m_s / (m0 z0) */
    real_t foothold_z_m;        /* z_f */
    real_t swing_height_m;      /* h */
    real_t period_s, inv_period_s, two_over_t_ss, inv_t_ds, inv_t_init, inv_t_final;
    real_t t_final_start_s;     /* start of the final double support */
    real_t t_end_s;             /* at rest from here on */
    real_t x_rest_m;            /* where the base comes to rest */
    gait_ss_plan_t ss[3];       /* GAIT_SS_*; a single step uses FIRST */
    gait_ss_prep_t prep_first, prep_last;   /* between gait_plan_prepare and gait_plan_place */
} gait_plan_t;

/* Desired state of a point in the plane: x, z, pitch and their rates. */
typedef struct {
    real_t x_m, z_m, pitch_rad;
    real_t xd_m_s, zd_m_s, pitchd_rad_s;
    real_t xdd_m_s2, zdd_m_s2, pitchdd_rad_s2;
} gait_state_t;

typedef struct {
    int phase;              /* GAIT_PHASE_* */
    int segment;            /* GAIT_SEG_* */
    unsigned support;       /* GAIT_SUPPORT_* */
    int swing_leg;          /* LEG_LEFT / LEG_RIGHT in single support, else -1 */
    int step;               /* the current single support, or the last one before this double support; 0 before the first */
    int steps_done;         /* planned touchdowns so far */
    int done;               /* the walk is over, the base at rest */
    real_t phase_time_s, phase_duration_s;   /* in the current segment; DONE: since the rest began, duration 0 */
    gait_state_t base;      /* base CoM (the hip axis), world */
    gait_state_t foot[2];   /* ankles [leg], world; a foot on the ground is at its foothold, at rest */
    real_t foothold_x_m[2]; /* where each foot stands, or lands if it swings */
    real_t liftoff_x_m;     /* the swinging foot's lift-off foothold; in double support the rear foot */
    real_t foothold_z_m;    /* planned ankle height of every foothold */
    real_t support_x_m;     /* p in single support; the feet's midpoint in double support */
    /* The swing leg's mass point and the GCIPM forcing u: single support
     * only, zero otherwise. */
    real_t swing_com_x_m, swing_com_z_m, swing_com_xd_m_s, swing_com_zd_m_s;
    real_t swing_com_xdd_m_s2, swing_com_zdd_m_s2;
    real_t u_m_s2;
} gait_ref_t;

void gait_params_default(gait_params_t *p);
/* Solves the plan; 0, or GAIT_PLAN_* bits. A singular boundary solve
 * (never met in range) leaves that step on the plain pendulum through
 * its support ankle. */
unsigned gait_plan(gait_plan_t *plan, const gait_params_t *p);
/* The same plan in two parts, the same numbers to the bit: a controller runs
 * prepare a cycle ahead, so that no control cycle pays for the whole solve.
 * The plan's bits are the OR of the two results; gait_eval needs both. */
/* All that does not depend on where the robot stands (p's start fields are ignored). */
unsigned gait_plan_prepare(gait_plan_t *plan, const gait_params_t *p);
/* The rest, from the start pose. */
unsigned gait_plan_place(gait_plan_t *plan, real_t base_x_start_m, real_t base_z_start_m, real_t foot_x_start_m);
void gait_eval(const gait_plan_t *plan, real_t t_s, gait_ref_t *out);
/* Start of single support k (1-based); the schedule's arithmetic. */
real_t gait_ss_start_s(const gait_plan_t *plan, int k);
/* Landing x of step k (k = 0: where the feet start). */
real_t gait_foothold_x(const gait_plan_t *plan, int k);

/* The swing's shape at c in [-1, 1] (c = 2 tau / t_ss - 1), with its first and
 * second derivatives in c, for a caller that re-times a swing (step_adjust). */
typedef struct {
    real_t q, dq, ddq;            /* progress from the lift-off point (0) to the foothold (1) */
    real_t beta, dbeta, ddbeta;   /* the height bump, 0 -> 1 -> 0, times swing_height above the foothold */
} gait_swing_shape_t;

void gait_swing_shape(real_t c, gait_swing_shape_t *out);

/* The touchdown detector's parameter table, one home per number: field,
 * default, unit, range, reason (R: a real, I: an int). gait_contact_update
 * takes them as gait_contact_params_clamp leaves them (the caller clamps once). */
#define GAIT_CONTACT_PARAM_TABLE(R, I)                                                                  \
    R(on_n, 20.0f, "N", 0.0f, 1000.0f, "contact above this: clear of noise and of a swinging foot")    \
    R(off_n, 5.0f, "N", 0.0f, 1000.0f, "lift-off below this (below on_n; else on_n gates it)")         \
    I(on_cycles, 2, "", 1, 100, "consecutive samples above on_n: a single spike is no touchdown")     \
    I(off_cycles, 1, "", 1, 100, "... below off_n: 1, an unloading foot is reported at once")

/* Touchdown detector on one foot's measured vertical force, with hysteresis
 * (the fields below); between the thresholds the state holds. A NaN sample
 * holds the state and restarts the count. */
typedef struct {
    real_t on_n, off_n;     /* contact above on_n, lift-off below off_n */
    int on_cycles, off_cycles;   /* consecutive samples that change the state */
} gait_contact_params_t;

typedef struct {
    int in_contact;
    int count;              /* consecutive samples towards the other state */
} gait_contact_t;

enum { GAIT_CONTACT_LIFTOFF = -1, GAIT_CONTACT_NONE = 0, GAIT_CONTACT_TOUCHDOWN = 1 };

void gait_contact_default(gait_contact_params_t *p);
/* Each field of the table within its range (NaN read as 0); returns 1 if
 * one was clamped. on_n above off_n is the detector's own rule. */
unsigned gait_contact_params_clamp(gait_contact_params_t *p);
void gait_contact_reset(gait_contact_t *c, int in_contact);
/* One sample; returns the edge it caused (GAIT_CONTACT_*). */
int gait_contact_update(const gait_contact_params_t *p, gait_contact_t *c, real_t fz_n);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_CORE_GAIT_H */
