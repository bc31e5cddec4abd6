/* On-line ZMP compensator (the paper's Section 4, Eq. 8-13;
 * docs/compensator.md): when the sensed ZMP leaves the safety band, a vertical
 * base acceleration that moves it back; when it is inside again, a cubic
 * that returns the base to its nominal height.
 *
 * zc_step gives an offset to the nominal base trajectory in z (dz, dz',
 * dz''), which the walking controller tracks with its base impedance: the
 * paper's on-line trajectory. ACTIVE: dz'' = K_gain e_acc, e_acc from the
 * paper's Eq. 12 (ZC_FORM_EQ12) or from the measured vertical force
 * (ZC_FORM_FORCE, the default); its singular denominators are floored at
 * den_min_m, keeping their sign. It is saturated so that the base stays in
 * its height range and the feet keep fz_min_n of load. RETURN: a cubic
 * from (dz, dz') to rest after return_s. An undefined ZMP never activates
 * it. It builds in float or Q16.16 (qreal.h). Pure: structs in and out.
 * Parameters: ZC_PARAM_TABLE below, their one home; each call takes them
 * as zc_params_clamp leaves them (the caller clamps once).
 */
#ifndef BIPED_CORE_ZMP_COMP_H
#define BIPED_CORE_ZMP_COMP_H

#include "core_util.h"
#include "qreal.h"   /* float, or Q16.16 with REAL_Q16 */
#include "robot_model.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { ZC_FORM_EQ12 = 0, ZC_FORM_FORCE = 1 };
enum { ZC_IDLE = 0, ZC_ACTIVE = 1, ZC_RETURN = 2 };
/* How the lift is spent (docs/compensator.md, "A lift is worth what it lasts"): PAPER,
 * Eq. 13 as written, braked wherever the stroke runs out; PLANNED, never braked while
 * the ZMP is outside, its speed what brake_m_s2 stops in the stroke left. */
enum { ZC_LIFT_PAPER = 0, ZC_LIFT_PLANNED = 1 };

/* What limited this cycle's command (zc_out_t.flags). */
enum {
    ZC_FLAG_SINGULAR = 1u << 0,      /* a denominator was floored */
    ZC_FLAG_SATURATED = 1u << 1,     /* |dz''| hit zdd_max */
    ZC_FLAG_UNLOAD = 1u << 2,        /* held back so the feet keep fz_min_n */
    ZC_FLAG_REACH = 1u << 3          /* held back by the base's height range */
};

/* The parameter table, float literals in both builds (docs/control.md). R: a qr_t held
 * by qr_clamp (a float NaN passes); F: a divisor, floored (NaN, below lo: lo); T: a qr_dt_t
 * floored so; I: an int; DR, DF: R and F rows the robot model gives (its range only). */
#define ZC_PARAM_TABLE(R, F, T, I, DR, DF)                                                                        \
    I(enabled, 1, "", 0, 1, "the compensator on; FW_CMD and --comp switch it")                                    \
    I(form, ZC_FORM_FORCE, "", ZC_FORM_EQ12, ZC_FORM_FORCE, "e_acc from the measured vertical load (ZC_FORM_*)")  \
    R(k_gain, 3.0f, "", 0.0f, 600.0f, "on the plateau where the command saturates; FW_CMD sets 0..600")           \
    R(band_m, 0.07f, "m", 0.0f, 0.5f, "the paper's safety band's width (its 7 cm)")                               \
    R(boundary_m, 0.035f, "m", -0.1f, 0.2f, "x_zmp,b: the band's front edge ahead of the supporting ankle (the foot's)") \
    I(act_on_heel, 0, "", 0, 1, "behind the heel a lift and its braking pay about the same: watched only")        \
    DF(m0_kg, "kg", 0.1f, 50.0f, "m0 of Eq. 12: the robot model's base with the supporting leg")                 \
    DR(ms_kg, "kg", 0.0f, 50.0f, "m_s of Eq. 12: the model's swing leg")                                          \
    DF(m_total_kg, "kg", 0.1f, 100.0f, "the model's robot, for the unloading guard")                              \
    DR(gravity_m_s2, "m/s2", 1.0f, 20.0f, "g of Eq. 12, the model's")                                             \
    F(den_min_m, 0.01f, "m", 1e-4f, 0.1f, "the denominators' floor: the base is rarely this near the band's edge") \
    R(zdd_max_m_s2, 6.0f, "m/s2", 0.0f, 20.0f, "0.6 g: the feet keep 40 % of the weight at the most negative command") \
    R(fz_min_n, 40.0f, "N", 0.0f, 500.0f, "the feet stay loaded: F_z + m dz'' never below this")                  \
    R(dz_min_m, -0.06f, "m", -0.2f, 0.0f, "the base may sink this far; more room is spent braking")               \
    R(dz_max_m, 0.03f, "m", 0.0f, 0.1f, "... and rise this far, the knee still bent")                             \
    I(lift, ZC_LIFT_PAPER, "", ZC_LIFT_PAPER, ZC_LIFT_PLANNED, "Eq. 13 as written; PLANNED keeps the lift until the ZMP is back") \
    R(brake_m_s2, 6.0f, "m/s2", 0.1f, 20.0f, "PLANNED: the return brakes as hard as zdd_max, once the ZMP is back") \
    F(hold_s, 0.15f, "s", 0.02f, 1.0f, "PLANNED: a lift that can last this long more, and still stop in its stroke") \
    R(return_s, 0.3f, "s", 0.05f, 0.99f, "the cubic's length: T^3 above a few Q16.16 LSB, within the 1 s clock")  \
    T(dt_s, CU_PERIOD_S, "s", 1e-5f, 0.1f, "the control period")

typedef struct {
    int enabled;
    int form;                 /* ZC_FORM_* */
    qr_t k_gain;              /* K_gain */
    qr_t band_m;              /* the safety band's width */
    qr_t boundary_m;          /* its front edge ahead of the supporting ankle; the rear edge band_m behind */
    int act_on_heel;          /* 1: a ZMP past the band's heel side is acted on too; 0: watched only */
    qr_t m0_kg, ms_kg;        /* base (with the support leg) and swing leg, for Eq. 12 */
    qr_t m_total_kg;          /* the robot, for the unloading guard */
    qr_t gravity_m_s2;
    qr_t den_min_m;           /* floor of |x_b - x0| and |x_zmp - x0| */
    qr_t zdd_max_m_s2;
    qr_t fz_min_n;            /* the feet keep at least this much load */
    qr_t dz_min_m, dz_max_m;  /* the base's height offset range */
    int lift;                 /* ZC_LIFT_* */
    qr_t brake_m_s2;          /* PLANNED: the braking rate the lift's speed is capped for */
    qr_t hold_s;              /* PLANNED: the horizon the lift is kept within its stroke for */
    qr_t return_s;            /* the cubic's duration */
    qr_dt_t dt_s;             /* the control period */
} zc_params_t;

typedef struct {
    int zmp_valid;
    qr_t zmp_rel_m;           /* sensed ZMP - supporting ankle */
    qr_t base_rel_m;          /* base x - supporting ankle */
    qr_t base_xdd_m_s2;       /* nominal base x acceleration (Eq. 12) */
    qr_t base_z_m;            /* base height above the ground (z0 of Eq. 12) */
    qr_t swing_rel_m, swing_z_m, swing_xdd_m_s2, swing_zdd_m_s2;   /* swing mass point; single support */
    qr_t fz_total_n;          /* measured vertical load of both feet */
    int single_support;       /* 0: Eq. 12's swing terms are left out */
} zc_input_t;

typedef struct {
    int mode;                 /* ZC_* */
    qr_t dz_m, dzd_m_s;       /* the offset, integrated */
    int braking;              /* RETURN of a PLANNED lift: still braking its rise, the cubic after */
    qr_t lift_m_s2;           /* ACTIVE, PLANNED: the lift held since the ZMP left the band */
    qr_dt_t ret_t_s;          /* time into the cubic */
    qr_t ret_c2, ret_c3;      /* the cubic dz(t) = dz0 + v0 t + c2 t^2 + c3 t^3 */
    qr_t ret_dz0, ret_v0;
} zc_state_t;

typedef struct {
    qr_t dz_m, dzd_m_s, dzdd_m_s2;   /* the offset to add to the nominal base z trajectory */
    qr_t e_acc_m_s2;                 /* this cycle's e_acc (0 unless active) */
    int mode;
    unsigned flags;                    /* ZC_FLAG_* */
} zc_out_t;

/* What decides whether the compensator may act this cycle, beside the
 * other balance laws (docs/compensator.md, "When it yields"). */
typedef struct {
    int planned_single;       /* the gait's single support, with a supporting leg */
    int swing_down;           /* ... whose swing foot the touchdown detector already has down */
    int stepping;             /* a landing being moved by capture-point stepping, or about to be */
    int balance_dcm;          /* the DCM law balances the base in x */
    int dcm_beyond;           /* ... and its capture point left the sole last cycle */
} zc_gate_t;

/* 1: a single support the compensator acts in. A swing foot already down
 * makes it a double support; a step being moved or a DCM law that holds
 * its capture point inside the sole takes the balance over. */
int zc_may_act(const zc_gate_t *g);

/* 1: a lift begun with ss_left_s of its single support to go has time to
 * rise through its stroke and stop, 2 sqrt(dz_max / zdd_max), before the
 * touchdown (docs/compensator.md, "When it yields"). */
int zc_lift_fits(const zc_params_t *p, qr_t ss_left_s);

/* The table's defaults; the masses and g from the robot model m. */
void zc_params_default(zc_params_t *p, const robot_model_t *m);
/* Each field of the table within its range (R, F, T, I above); returns 1
 * if one was changed (or is a NaN an R row passes). */
unsigned zc_params_clamp(zc_params_t *p);
void zc_reset(zc_state_t *s);
/* e_acc of the chosen form for a ZMP at zmp_rel outside the band on the
 * side of boundary x_b; flags get ZC_FLAG_SINGULAR if a floor was used. */
qr_t zc_e_acc(const zc_params_t *p, const zc_input_t *in, qr_t boundary_rel_m, unsigned *flags);
void zc_step(const zc_params_t *p, zc_state_t *s, const zc_input_t *in, zc_out_t *out);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_CORE_ZMP_COMP_H */
