/* Divergent component of motion (capture point) balance in x, beyond the
 * paper: the base's x row of the walking controller with
 * walk_params_t.balance = WALK_BALANCE_DCM (docs/balance.md).
 *
 * The robot is the gait planner's linear inverted pendulum, x'' = w^2 (x -
 * p) + u, p the centre of pressure; its divergent component xi = x + x'/w
 * is steered by the CoP alone. dcm_step commands
 *     p = p_r + k (xi - xi_r),   clamped to [cop_lo, cop_hi],
 * p_r and xi_r the reference's, and realises it as the acceleration x'' =
 * w^2 (x - p) + u. The commanded CoP moves at most cop_rate_max_m_s
 * (dcm_state_t keeps the last one): a landing foot widens the CoP's range
 * at once, but its load follows only as fast as the legs move it.
 *
 * Parameters: DCM_PARAM_TABLE below, their one home; dcm_step takes them
 * as dcm_params_clamp leaves them (the caller clamps once, not every
 * cycle). Pure, float real_t, one division by a floored w^2.
 */
#ifndef BIPED_CORE_DCM_H
#define BIPED_CORE_DCM_H

#include "core_util.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The parameter table (field, default, unit, range, reason), the one home of
 * each number: dcm_params_default and dcm_params_clamp read it.
 * R: a real, I: an int (none yet). */
#define DCM_PARAM_TABLE(R, I)                                                                                        \
    R(omega_rad_s, 4.11f, "rad/s", 1.0f, 10.0f, "sqrt(g / z0): the node's start_walk sets the gait plan's")          \
    R(gain, 5.0f, "", 1.0f, 10.0f, "k: the CoP on the sole's edge early in a hard push (--dcm-gain)")                \
    R(cop_rate_max_m_s, 5.0f, "m/s", 0.1f, 100.0f, "a landing foot's load follows its CoP as fast as the legs move") \
    R(dt_s, CU_PERIOD_S, "s", 1e-4f, 0.1f, "the control period, for the rate limit: the node's start_walk sets it")

typedef struct {
    real_t omega_rad_s;   /* w of the pendulum */
    real_t gain;          /* k: the DCM error's feedback onto the CoP */
    real_t cop_rate_max_m_s;  /* the commanded CoP's speed, at most */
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
/* Each field of the table within its range (NaN read as 0); returns 1 if
 * one was clamped. */
unsigned dcm_params_clamp(dcm_params_t *p);
void dcm_reset(dcm_state_t *s);
void dcm_step(const dcm_params_t *p, dcm_state_t *s, const dcm_input_t *in, dcm_out_t *out);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_CORE_DCM_H */
