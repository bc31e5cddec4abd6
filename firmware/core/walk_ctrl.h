/* Walking controller (the paper's Sections 3-4, Eq. 4-7; docs/control.md):
 * the supporting leg's torques realise a base impedance (Eq. 7), each free
 * foot follows its own impedance (Eq. 4), and a foot that touches down is
 * modulated: stiff damping, held on the pad, pressing with its load.
 *
 * walk_ctrl_step, one cycle: the estimated state q, qd (fbd coordinates),
 * the foot sensors' wrenches, the touchdown detectors, the gait reference
 * with the legs' roles (walk_roles) and the ZMP compensator's z offset in;
 * six saturated joint torques and the stages' figures (walk_out_t) out.
 * Its stages, in order: the base's acceleration (Eq. 7, or the DCM law's
 * x row with WALK_BALANCE_DCM), each leg's foot and joint accelerations,
 * the supporting foot's wrench from the base rows of the inverse dynamics,
 * that wrench held inside the sole, the torques, saturation.
 *
 * Parameters: WALK_PARAM_TABLE below, their one home. walk_state_t keeps
 * what outlives a cycle (the modulation, the DCM law's last CoP).
 * Pure: parameters, state and inputs in, torques out; every division by a
 * state-dependent quantity is floored. WALK_FLAG_* say which guard acted.
 */
#ifndef BIPED_CORE_WALK_CTRL_H
#define BIPED_CORE_WALK_CTRL_H

#include "core_util.h"
#include "dcm.h"
#include "fbd.h"
#include "gait.h"
#include "robot_model.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { WALK_AX_X = 0, WALK_AX_Z = 1, WALK_AX_PITCH = 2, WALK_NAX = 3 };

/* How the base's x acceleration is chosen (walk_params_t.balance). */
enum {
    WALK_BALANCE_PAPER = 0,   /* the paper's base impedance, Eq. 7, fixed through the walk */
    WALK_BALANCE_DCM = 1      /* the capture point's CoP law (dcm.h); z and pitch keep Eq. 7 */
};

enum {
    WALK_ROLE_SUPPORT = 0,   /* the constrained leg of Eq. 1 / 6 */
    WALK_ROLE_SWING = 1,     /* the unconstrained leg of Eq. 2 / 5 */
    WALK_ROLE_ACCEPT = 2     /* unconstrained, on the ground, taking weight */
};

/* Flags of one cycle (walk_out_t.flags). */
enum {
    WALK_FLAG_COP_LIMITED = 1u << 0,    /* a foot's moment was cut to its sole (support or accepting) */
    WALK_FLAG_TAU_SATURATED = 1u << 1,  /* a torque hit its limit */
    WALK_FLAG_LEG_SINGULAR = 1u << 2,   /* a leg Jacobian's determinant was floored */
    WALK_FLAG_UNLOADED = 1u << 3,       /* the support foot would have to pull the ground */
    WALK_FLAG_BAD_INPUT = 1u << 4,      /* a NaN input was replaced by zero */
    WALK_FLAG_DAMPING_CAPPED = 1u << 5, /* a free foot's damping hit its cap */
    WALK_FLAG_BASE_X_RELAXED = 1u << 6, /* the base x acceleration gave way to the sole limit */
    WALK_FLAG_LOAD_SHIFTED = 1u << 7    /* moment or weight moved to the pressing foot ahead */
};

/* The parameter table, one home per number: field, default, unit, range,
 * reason (R: a real, I: an int). walk_params_default and walk_params_clamp
 * read it; the fields it does not list are derived. */
#define WALK_PARAM_TABLE(R, I)                                                                                  \
    R(dt_s, CU_PERIOD_S, "s", 1e-4f, 0.1f, "the control period, for the damping cap")                           \
    R(foot_stiffness[WALK_AX_X], 2000.0f, "N/m", 0.0f, 1e5f, "a free foot's K_u in x")                          \
    R(foot_stiffness[WALK_AX_Z], 2000.0f, "N/m", 0.0f, 1e5f, "a free foot's K_u in z")                          \
    R(foot_stiffness[WALK_AX_PITCH], 20.0f, "N.m/rad", 0.0f, 1e3f, "a free foot's K_u in pitch")                \
    R(foot_zeta, 0.7f, "", 0.0f, 5.0f, "a free foot's damping ratio in the air")                                \
    R(foot_zeta_contact, 50.0f, "", 0.0f, 100.0f, "after touchdown: the paper's impedance modulation")           \
    R(foot_damping_cap, 0.1f, "1/T", 0.0f, 2.0f, "a double support's closed chain holds far less than dead beat (1)") \
    R(support_pitch_damping_nms, 1.0f, "N.m.s/rad", 0.0f, 5.0f, "damps the supporting foot's rocking on the pad") \
    I(relax_base_x, 1, "", 0, 1, "a sole that cannot carry the moment gives up base x, not the trunk's pitch")  \
    R(touchdown_search_m_s, 0.30f, "m/s", 0.0f, 1.0f, "a foot due down that has not landed goes on down")      \
    R(touchdown_search_max_m, 0.02f, "m", 0.0f, 0.05f, "... this far below its planned landing at most")        \
    R(base_mass[WALK_AX_X], 11.3f, "kg", 1e-3f, 1e4f, "M0 in x: the robot's apparent inertia at the base")     \
    R(base_mass[WALK_AX_Z], 12.4f, "kg", 1e-3f, 1e4f, "M0 in z (tests/test_walk.py derives both)")              \
    R(base_mass[WALK_AX_PITCH], 0.108f, "kg.m2", 1e-3f, 1e4f, "M0 in pitch")                                    \
    R(base_omega_rad_s[WALK_AX_X], 8.0f, "rad/s", 0.5f, 20.0f, "the base impedance's natural frequency in x: K0 = M0 w^2") \
    R(base_omega_rad_s[WALK_AX_Z], 8.0f, "rad/s", 0.5f, 20.0f, "... in z")                                     \
    R(base_omega_rad_s[WALK_AX_PITCH], 10.0f, "rad/s", 0.5f, 20.0f, "... in pitch")                            \
    R(base_zeta, 1.0f, "", 0.1f, 5.0f, "the base impedance critically damped")                                  \
    I(balance, WALK_BALANCE_PAPER, "", 0, 1, "the paper's base impedance, or the DCM law (WALK_BALANCE_*)")      \
    R(dcm_cop_margin_m, 0.006f, "m", 0.0f, 0.05f, "the DCM law's CoP this far inside the sole")                 \
    R(dcm_ds_margin_m, 0.010f, "m", 0.0f, 0.05f, "... with both feet down, where its CoP is the pendulum's")    \
    I(modulation, 1, "", 0, 1, "the paper's impedance modulation; 0 is the ablation")                            \
    R(touchdown_min_phase, 0.25f, "", 0.0f, 1.0f, "a contact in a swing's first quarter is its lift-off's bounce") \
    R(pad_thickness_m, 0.01f, "m", 0.0f, 0.05f, "t_pad, the pad the sole presses into")                         \
    R(tau_max_nm[JOINT_HIP], 60.0f, "N.m", 0.0f, 500.0f, "the hip drive's limit")                               \
    R(tau_max_nm[JOINT_KNEE], 80.0f, "N.m", 0.0f, 500.0f, "the knee drive's limit")                             \
    R(tau_max_nm[JOINT_ANKLE], 20.0f, "N.m", 0.0f, 500.0f, "the ankle drive's limit")                           \
    R(cop_margin_m, 0.005f, "m", 0.0f, 0.05f, "the supporting foot's CoP this far inside its sole")             \
    R(accept_cop_margin_m, 0.01f, "m", 0.0f, 0.05f, "a landing foot's CoP further in: its pad still settles")   \
    I(load_shift, 1, "", 0, 1, "a sole that cannot brake hands moment, then weight, to the foot ahead")         \
    R(load_shift_min_n, 10.0f, "N", 0.0f, 200.0f, "... leaving the supporting foot at least this")              \
    R(load_shift_deadband_nm, 2.0f, "N.m", 0.0f, 20.0f, "... past twice the nominal walk's largest excess")     \
    R(leg_det_min_m2, 0.005f, "m2", 1e-6f, 0.1f, "the floor of |det J_leg|: a straight knee is not solved")

typedef struct {
    robot_model_t model;
    real_t dt_s;                 /* control period, for the damping cap */
    /* Free foot stiffness K_u per axis x, z, pitch: N/m, N/m, N.m/rad (M_u
     * is the leg's own, see above). */
    real_t foot_stiffness[WALK_NAX];
    real_t foot_zeta;            /* damping ratio in the air */
    real_t foot_zeta_contact;    /* after touchdown, times critical */
    /* Cap of the damping rate B_u / M_u, times 1 / T: 1 is dead beat, 2 a lone
     * foot's stability limit, and a double support's closed chain holds far less. */
    real_t foot_damping_cap;
    /* Ankle damping of the supporting foot's rocking on the pad, N.m.s/rad;
     * ranged near the foot's explicit-damping bound 2 I / T. */
    real_t support_pitch_damping_nms;
    /* 1: when the sole limit binds, the base's x acceleration gives way
     * (the trunk keeps its pitch); 0: the moment is clipped. */
    int relax_base_x;
    /* Base impedance (M0, K0 per axis); K0 = M0 omega^2 by default. */
    real_t base_mass[WALK_NAX], base_stiffness[WALK_NAX];
    real_t base_omega_rad_s[WALK_NAX];
    real_t base_zeta;
    int balance;                 /* WALK_BALANCE_* */
    dcm_params_t dcm;            /* WALK_BALANCE_DCM; omega from the gait plan */
    real_t dcm_cop_margin_m;     /* the DCM law's CoP kept this far inside the feet on the ground */
    real_t dcm_ds_margin_m;      /* ... and this far with both feet on the ground */
    int modulation;              /* 1: the paper; 0: the ablation */
    /* A swing foot's contact before this fraction of its single support is
     * not its touchdown (0..1): a trailing foot that leaves slowly, or a scuff. */
    real_t touchdown_min_phase;
    real_t pad_thickness_m;      /* t_pad */
    real_t contact_z_m;          /* z_c: the ankle of a sole resting on the unloaded pad */
    real_t touchdown_search_m_s; /* an accepting foot not yet down keeps descending at this rate */
    real_t touchdown_search_max_m;   /* ... this far below its planned landing height at most */
    real_t weight_n;             /* the robot's weight */
    real_t tau_max_nm[ROBOT_LEG_JOINTS];   /* hip, knee, ankle */
    real_t cop_margin_m;         /* support CoP kept this far inside the sole */
    real_t accept_cop_margin_m;  /* an accepting foot's CoP kept this far inside its sole */
    int load_shift;              /* 1: a double support moves weight to the other foot before giving up base x */
    real_t load_shift_min_n;     /* ... leaving the supporting foot at least this */
    real_t load_shift_deadband_nm;   /* ... once the moment is this far past its toe limit */
    real_t leg_det_min_m2;       /* floor of |det J_leg| */
} walk_params_t;

typedef struct {
    int role[2];                 /* WALK_ROLE_* [leg] */
    real_t load_n[2];            /* w: the vertical load an accepting leg should carry */
} walk_roles_t;

typedef struct {
    real_t q[FBD_NDOF], qd[FBD_NDOF];   /* estimated base + measured joints */
    fbd_wrench_t foot[2];               /* the foot sensors: ground on foot */
    int contact[2];                     /* touchdown detector states */
    const gait_ref_t *ref;
    walk_roles_t roles;
    /* The ZMP compensator's offset to the base's nominal height, its rate
     * and acceleration (zmp_comp), added to the gait reference. */
    real_t base_dz_m, base_dzd_m_s, base_dzdd_m_s2;
} walk_input_t;

typedef struct {
    dcm_state_t dcm;             /* WALK_BALANCE_DCM: the last commanded CoP */
    int modulated[2];            /* a free foot after its touchdown */
    int prev_role[2];
    int prev_contact[2];
} walk_state_t;

typedef struct {
    real_t tau_nm[ROBOT_NUM_JOINTS];
    real_t base_acc_cmd[WALK_NAX];      /* a0 of step 1 */
    real_t foot_acc_cmd[2][WALK_NAX];   /* step 2 */
    real_t foot_mass[2][WALK_NAX];      /* M_u = Lambda_ii of the free legs (0 for the support leg) */
    real_t foot_damping[2][WALK_NAX];   /* B_u as applied */
    dcm_out_t dcm;                      /* WALK_BALANCE_DCM: the law's figures (zero otherwise) */
    int dcm_beyond;                     /* single support: the capture point beyond the CoP's range */
    fbd_wrench_t support_wrench;        /* w_c, after the sole limit */
    fbd_wrench_t free_wrench[2];        /* the free feet's wrenches the torques assume (measured, or pressed) */
    int support_leg;                    /* -1 when no leg supports */
    unsigned flags;                     /* WALK_FLAG_* */
} walk_out_t;

void walk_params_default(walk_params_t *p);
/* The fields that follow from the table's rows and the model: K0 = M0 w^2
 * per axis, the sole's contact height, the robot's weight. */
void walk_params_derive(walk_params_t *p);
/* Each field of the table within its range; returns 1 if one was clamped. */
unsigned walk_params_clamp(walk_params_t *p);
void walk_state_reset(walk_state_t *s);

/* The legs' roles at this point of the gait and the accepting leg's load w,
 * ramped on a smoothstep (the initial double support's first half lowers the
 * base instead; docs/control.md, "The walking controller"). */
void walk_roles(const walk_params_t *p, const gait_ref_t *ref, walk_roles_t *out);

void walk_ctrl_step(const walk_params_t *p, walk_state_t *s, const walk_input_t *in, walk_out_t *out);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_CORE_WALK_CTRL_H */
