/* One axis of a free foot's impedance (the paper's Eq. 4) and its
 * modulation at touchdown: the law walk_ctrl runs on each axis of a foot
 * that is not the supporting one (walk_ctrl.h, steps 2 and "Impedance
 * modulation"). It builds in float or in Q16.16 (qreal.h): a fixed-point
 * target runs this stage and the ZMP compensator in integers.
 *
 * Given the axis's stiffness K, the damping ratio in use (the swing's, or
 * zeta_contact after touchdown) and the foot's mobility
 * (J H^-1 J^T)_ii = 1 / Lambda_ii:
 *     D = 2 zeta sqrt(K / Lambda), at most cap / T
 * and either, in the air,
 *     acc   = xdd_d - D (xd - xd_d) - (K / Lambda) (x - x_d)
 * or, pressing on the ground,
 *     force = f0 - Lambda D (xd - xd_d) - K (x - x_d)
 * with f0 = K_z t_pad - w on the vertical axis while the pad is squeezed
 * (fi_press_force). The caller adds Lambda^-1 (f0 - f) to acc in the air.
 */
#ifndef BIPED_CORE_FOOT_IMP_H
#define BIPED_CORE_FOOT_IMP_H

#include "qreal.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    qr_t stiffness;       /* K_ii: N/m (x, z), N.m/rad (pitch) */
    qr_t zeta;            /* the damping ratio in use */
    qr_t mobility;        /* (J H^-1 J^T)_ii, floored to [1e-3, 1e4] */
    qr_t damping_cap;     /* B_u / M_u at most damping_cap / T */
    qr_dt_t dt_s;         /* T, 1e-4..0.1 s */
    int pressing;         /* 1: the force form, 0: the acceleration form */
    qr_t x, x_ref;        /* the axis's position and its reference */
    qr_t v, v_ref;
    qr_t a_ref;           /* its reference acceleration (the air form) */
    qr_t f0;              /* the modulation's force on this axis (0 off the vertical) */
} fi_axis_in_t;

typedef struct {
    qr_t mass;            /* Lambda_ii */
    qr_t damping;         /* Lambda_ii D_ii = B_u */
    qr_t acc;             /* the air form's acceleration (0 when pressing) */
    qr_t force;           /* the pressing form's force (0 in the air) */
    int capped;           /* D hit its cap */
} fi_axis_out_t;

void fi_axis(const fi_axis_in_t *in, fi_axis_out_t *out);

/* f0's vertical part while the pad is squeezed: K_z t_pad - w. */
qr_t fi_press_force(qr_t stiffness_z, qr_t pad_thickness_m, qr_t load_n);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_CORE_FOOT_IMP_H */
