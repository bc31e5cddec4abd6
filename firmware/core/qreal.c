#include "qreal.h"

#ifdef REAL_Q16

int64_t qr_div_round(int64_t n, int64_t d)
{
    const int64_t q = n / d, r = n % d;
    const int64_t ar = r < 0 ? -r : r, ad = d < 0 ? -d : d;
    return 2 * ar >= ad ? q + ((n < 0) != (d < 0) ? -1 : 1) : q;
}

qr_t qr_mul(qr_t a, qr_t b)
{
    return qr_sat(qr_round_shift((int64_t)a * b, QR_FRAC));
}

qr_t qr_sqrt(qr_t a)
{
    if (a <= 0) {
        return 0;
    }
    uint64_t v = (uint64_t)a << QR_FRAC, root = 0, bit = (uint64_t)1 << 62;
    while (bit > v) {
        bit >>= 2;
    }
    while (bit != 0) {
        if (v >= root + bit) {
            v -= root + bit;
            root = (root >> 1) + bit;
        } else {
            root >>= 1;
        }
        bit >>= 2;
    }
    return (qr_t)(v > root ? root + 1 : root);   /* to nearest */
}

qr_t qr_from_real(real_t x)
{
    if (!(x == x)) {
        return 0;                      /* NaN: the safe zero, as real_sanitize */
    }
    const real_t s = x * R(65536.0f);
    if (s >= R(2147483520.0f) || s <= R(-2147483520.0f)) {
        return s > R(0.0f) ? QR_MAX : QR_MIN;
    }
    /* From 2^23 on a float is an integer already, and adding a half
     * would round a second time. */
    if (real_abs(s) >= R(8388608.0f)) {
        return (qr_t)s;
    }
    return (qr_t)(s < R(0.0f) ? s - R(0.5f) : s + R(0.5f));
}

#endif
