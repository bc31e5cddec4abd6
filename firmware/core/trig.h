/* Single-precision sine and cosine of the core's own, so that the node's
 * output is the same function of its input on every CPU: libm's sinf and
 * cosf differ in their last bits between C libraries (glibc on the host,
 * newlib on the MCU), and a torque one LSB apart is a different frame.
 *
 * Cody-Waite reduction by pi/2 in three parts (each product with the
 * quadrant exact for |x| <= TRIG_X_MAX), then polynomials on
 * [-pi/4, pi/4] fitted here by weighted least squares to the relative
 * error: within 1 ulp of the rounded true value over the range. Only
 * +, -, * of floats in a fixed order: built without FMA contraction
 * (-ffp-contract=off), every IEEE-754 CPU rounds them alike.
 *
 * |x| beyond TRIG_X_MAX is clamped to it (no angle of this robot comes
 * near; a NaN gives NaN).
 */
#ifndef BIPED_CORE_TRIG_H
#define BIPED_CORE_TRIG_H

#ifdef __cplusplus
extern "C" {
#endif

#define TRIG_X_MAX 1.0e4f

float trig_sin(float x);
float trig_cos(float x);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_CORE_TRIG_H */
