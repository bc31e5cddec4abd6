#include "trig.h"

/* pi/2 = PIO2_1 + PIO2_2 + PIO2_3: 8 and 11 significant bits in the first
 * two, so that k * PIO2_1 and k * PIO2_2 are exact floats for
 * |k| < 2^13 (TRIG_X_MAX * 2 / pi). */
#define PIO2_1 1.5703125f
#define PIO2_2 4.83751296997070312e-04f
#define PIO2_3 7.54979012640433211e-08f
#define TWO_OVER_PI 0.636619772f

/* sin r = r + r^3 (S0 + S1 r^2 + S2 r^4), cos r = 1 - r^2/2 + r^4 (C0 +
 * C1 r^2 + C2 r^4), |r| <= pi/4. */
#define S0 -0.16666656732559204f
#define S1 0.008332310244441032f
#define S2 -0.00019535422325134277f
#define C0 0.04166664928197861f
#define C1 -0.0013887458480894566f
#define C2 2.4449445845675655e-05f

static float poly_sin(float r)
{
    const float u = r * r;
    return r + (r * u) * (S0 + u * (S1 + u * S2));
}

static float poly_cos(float r)
{
    const float u = r * r;
    return (1.0f - u * 0.5f) + (u * u) * (C0 + u * (C1 + u * C2));
}

/* r = x - k pi/2 and k's quadrant. */
static float reduce(float x, unsigned *quadrant)
{
    if (x > TRIG_X_MAX) {
        x = TRIG_X_MAX;
    } else if (x < -TRIG_X_MAX) {
        x = -TRIG_X_MAX;
    }
    const float q = x * TWO_OVER_PI;
    const int k = (int)(q + (q >= 0.0f ? 0.5f : -0.5f));
    const float fk = (float)k;
    *quadrant = (unsigned)k & 3u;
    return ((x - fk * PIO2_1) - fk * PIO2_2) - fk * PIO2_3;
}

/* sin(r + q pi/2). */
static float sin_quadrant(float r, unsigned q)
{
    switch (q & 3u) {
    case 0u: return poly_sin(r);
    case 1u: return poly_cos(r);
    case 2u: return -poly_sin(r);
    default: return -poly_cos(r);
    }
}

float trig_sin(float x)
{
    if (x != x) {
        return x;
    }
    unsigned q;
    const float r = reduce(x, &q);
    return sin_quadrant(r, q);
}

/* cos x = sin(x + pi/2): one quadrant on. */
float trig_cos(float x)
{
    if (x != x) {
        return x;
    }
    unsigned q;
    const float r = reduce(x, &q);
    return sin_quadrant(r, q + 1u);
}
