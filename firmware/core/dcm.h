/* Divergent component of motion (capture point) balance in x: a modern
 * alternative to the paper's stiff time-indexed base impedance, selected
 * by walk_params_t.balance (docs/firmware.md, "Balance modes").
 *
 * The robot is taken as the linear inverted pendulum of the gait planner,
 *     x'' = w^2 (x - p) + u,   w = sqrt(g / z0),
 * u the GCIPM's swing-leg forcing, p the centre of pressure. Its divergent
 * component xi = x + x'/w moves as xi' = w (xi - p) + u / w, so only the
 * CoP steers it. The reference (x_r, x_r', x_r'') defines the reference
 * CoP p_r = x_r - (x_r'' - u) / w^2 and xi_r; the law commands
 *     p = p_r + k (xi - xi_r),   clamped to [cop_lo, cop_hi],
 * and realises it through the acceleration x'' = w^2 (x - p) + u.
 * Unsaturated the DCM error decays as exp(-(k - 1) w t) for k > 1.
 *
 * x is the whole robot's CoM expressed on the base's reference: the
 * walking controller passes x_r plus the CoM's error, so that a push,
 * which moves the base and not the swing foot, counts for the mass that
 * moved. In single support the controller puts p - p_r on top of the CoP
 * the whole body needs for the plan itself (walk_ctrl.c,
 * dcm_support_moment).
 *
 * The commanded CoP moves at most cop_rate_max_m_s (dcm_state_t keeps the
 * last one): a foot that touches down widens the CoP's range at once, but
 * the load can only follow its CoP as fast as the legs move it; a CoP
 * that jumped onto a landing foot tipped it.
 *
 * Pure, float real_t, one division by a floored w^2.
 */
#ifndef BIPED_CORE_DCM_H
#define BIPED_CORE_DCM_H

#include "real.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    real_t omega_rad_s;   /* w of the pendulum, 1..10 rad/s (sqrt(g / z0)) */
    real_t gain;          /* k, 1..10: the DCM error's feedback onto the CoP */
    real_t cop_rate_max_m_s;  /* the commanded CoP's speed, 0.1..100 m/s */
    real_t dt_s;          /* control period */
} dcm_params_t;

typedef struct {
    real_t cop_m;         /* the last commanded CoP */
    int valid;            /* 0: none yet, the next command is not rate limited */
} dcm_state_t;

typedef struct {
    real_t x_m, xd_m_s;                       /* the base, estimated */
    real_t x_ref_m, xd_ref_m_s, xdd_ref_m_s2; /* its reference */
    real_t u_m_s2;                            /* the reference's swing-leg forcing (0 outside single support) */
    real_t cop_lo_m, cop_hi_m;                /* where the CoP can be: the feet on the ground, less margins */
} dcm_input_t;

typedef struct {
    real_t xi_m, xi_ref_m;        /* the DCM and its reference */
    real_t cop_ref_m;             /* p_r */
    real_t cop_cmd_m;             /* p, after the clamp */
    real_t xdd_cmd_m_s2;          /* the base acceleration that realises it */
    int saturated;                /* the clamp or the rate limit acted */
} dcm_out_t;

void dcm_params_default(dcm_params_t *p);
void dcm_reset(dcm_state_t *s);
void dcm_step(const dcm_params_t *p, dcm_state_t *s, const dcm_input_t *in, dcm_out_t *out);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_CORE_DCM_H */
