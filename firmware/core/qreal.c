#include "qreal.h"

#ifdef REAL_Q16

/* n / d and its remainder for d != 0, without the library's 64-bit
 * division, which the MCU image has no flash for: hardware divisions where
 * the operands allow, else shift and subtract over the quotient's bits. */
static uint64_t udivmod(uint64_t n, uint64_t d, uint64_t *rem)
{
    if ((n >> 32) == 0 && (d >> 32) == 0) {
        const uint32_t q32 = (uint32_t)n / (uint32_t)d;
        *rem = (uint32_t)n - q32 * (uint32_t)d;
        return q32;
    }
    if ((d >> 16) == 0 && (n >> 48) == 0) {
        /* Two hardware divisions in base 2^16: the first's remainder is
         * below d < 2^16, so the second's dividend fits 32 bits. */
        const uint32_t dd = (uint32_t)d, hi = (uint32_t)(n >> 16);
        const uint32_t q1 = hi / dd, lo = ((hi - q1 * dd) << 16) | (uint32_t)(n & 0xFFFFu);
        const uint32_t q0 = lo / dd;
        *rem = lo - q0 * dd;
        return ((uint64_t)q1 << 16) | q0;
    }
    if (n < d) {
        *rem = n;
        return 0;
    }
    int shift = __builtin_clzll(d) - __builtin_clzll(n);
    d <<= shift;
    uint64_t q = 0;
    for (; shift >= 0; --shift) {
        q <<= 1;
        if (n >= d) {
            n -= d;
            q |= 1u;
        }
        d >>= 1;
    }
    *rem = n;
    return q;
}

int64_t qr_div_round(int64_t n, int64_t d)
{
    const uint64_t an = n < 0 ? (uint64_t)0 - (uint64_t)n : (uint64_t)n;
    const uint64_t ad = d < 0 ? (uint64_t)0 - (uint64_t)d : (uint64_t)d;
    uint64_t r;
    uint64_t q = udivmod(an, ad, &r);
    q += r >= ad - r;          /* 2 r >= d without the overflow: halves away from zero */
    return (n < 0) != (d < 0) ? -(int64_t)q : (int64_t)q;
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
