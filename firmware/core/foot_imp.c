#include "foot_imp.h"

void fi_axis(const fi_axis_in_t *in, fi_axis_out_t *out)
{
    /* Lambda_ii = 1 / (J H^-1 J^T)_ii, floored: the diagonal of a
     * positive definite matrix is positive. */
    const qr_t mob = qr_clamp(in->mobility, QR(1e-3f), QR(1e4f));
    const qr_t lam = qr_div(QR(1.0f), mob);
    /* D_ii = 2 zeta sqrt(K_ii / Lambda_ii) = B_ii / Lambda_ii */
    qr_t d = qr_mul(qr_mul(QR(2.0f), in->zeta), qr_sqrt(qr_abs(qr_mul(in->stiffness, mob))));
    const qr_t d_max = qr_div_dt(in->damping_cap, in->dt_s);
    out->capped = d > d_max;
    if (out->capped) {
        d = d_max;
    }
    out->mass = lam;
    out->damping = qr_mul(d, lam);
    out->acc = out->force = QR(0.0f);
    if (in->pressing) {
        out->force = qr_sub(qr_sub(in->f0, qr_mul(qr_mul(d, lam), qr_sub(in->v, in->v_ref))),
                            qr_mul(in->stiffness, qr_sub(in->x, in->x_ref)));
    } else {
        out->acc = qr_sub(qr_sub(in->a_ref, qr_mul(d, qr_sub(in->v, in->v_ref))),
                          qr_mul(qr_mul(in->stiffness, mob), qr_sub(in->x, in->x_ref)));
    }
}

qr_t fi_press_force(qr_t stiffness_z, qr_t pad_thickness_m, qr_t load_n)
{
    return qr_sub(qr_mul(stiffness_z, pad_thickness_m), load_n);
}
