/* A flat C API over the touchdown impedance law (firmware/core/foot_imp.h)
 * for the Python bindings (tests/zmp_comp.py): floats in and out, in
 * either build of the law (float, or Q16.16 in build/q16/libfwapp.so). */
#include "foot_imp.h"

/* in: stiffness, zeta, mobility, damping_cap, dt, pressing, x, x_ref, v,
 * v_ref, a_ref, f0 (12 floats); out: mass, damping, acc, force, capped. */
void fi_shim_axis(const float *in, float *out)
{
    const fi_axis_in_t ax = {
        qr_from_real(in[0]), qr_from_real(in[1]), qr_from_real(in[2]), qr_from_real(in[3]),
        qr_dt_from_real(in[4]), in[5] != 0.0f,
        qr_from_real(in[6]), qr_from_real(in[7]), qr_from_real(in[8]), qr_from_real(in[9]),
        qr_from_real(in[10]), qr_from_real(in[11]),
    };
    fi_axis_out_t o;
    fi_axis(&ax, &o);
    out[0] = qr_to_real(o.mass);
    out[1] = qr_to_real(o.damping);
    out[2] = qr_to_real(o.acc);
    out[3] = qr_to_real(o.force);
    out[4] = (float)o.capped;
}
