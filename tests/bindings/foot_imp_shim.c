/* A flat C API over the touchdown impedance law (firmware/core/foot_imp.h)
 * for the Python bindings (zmp_comp.py beside it): floats in and out, in
 * either build of the law (float, or Q16.16 in build/q16/libfwapp.so). */
#include "foot_imp.h"
#include "shim_abi.h"

static const shim_abi_t k_abi[] = {
    { "in", 12 }, { "out", 5 },
};
SHIM_ABI(fi_shim, k_abi)

/* in: stiffness, zeta, mobility, damping_cap, dt, pressing, x, x_ref, v,
 * v_ref, a_ref, f0 (12 floats); out: mass, damping, acc, force, capped. */
void fi_shim_axis(const float *in, float *out)
{
    const fi_axis_in_t ax = {
        .stiffness = qr_from_real(in[0]), .zeta = qr_from_real(in[1]), .mobility = qr_from_real(in[2]),
        .damping_cap = qr_from_real(in[3]), .dt_s = qr_dt_from_real(in[4]), .pressing = in[5] != 0.0f,
        .x = qr_from_real(in[6]), .x_ref = qr_from_real(in[7]), .v = qr_from_real(in[8]),
        .v_ref = qr_from_real(in[9]), .a_ref = qr_from_real(in[10]), .f0 = qr_from_real(in[11]),
    };
    fi_axis_out_t o;
    fi_axis(&ax, &o);
    out[0] = qr_to_real(o.mass);
    out[1] = qr_to_real(o.damping);
    out[2] = qr_to_real(o.acc);
    out[3] = qr_to_real(o.force);
    out[4] = (float)o.capped;
}
