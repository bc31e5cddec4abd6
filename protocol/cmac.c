/* AES-128-CMAC (cmac.h). */
#include "cmac.h"

#include <string.h>

static uint8_t s_box[256];
static int s_box_ready;

static uint8_t rotl8(uint8_t x, unsigned n)
{
    return (uint8_t)((uint8_t)(x << n) | (uint8_t)(x >> (8u - n)));
}

/* The S-box from its definition: p walks GF(2^8)* by multiplying by 3, q
 * by dividing by 3, so q is p's inverse; the affine map follows. */
static void make_s_box(void)
{
    uint8_t p = 1, q = 1;
    do {
        p = (uint8_t)(p ^ (uint8_t)(p << 1) ^ ((p & 0x80u) ? 0x1Bu : 0u));
        q = (uint8_t)(q ^ (uint8_t)(q << 1));
        q = (uint8_t)(q ^ (uint8_t)(q << 2));
        q = (uint8_t)(q ^ (uint8_t)(q << 4));
        if (q & 0x80u) {
            q = (uint8_t)(q ^ 0x09u);
        }
        s_box[p] = (uint8_t)(q ^ rotl8(q, 1) ^ rotl8(q, 2) ^ rotl8(q, 3) ^ rotl8(q, 4) ^ 0x63u);
    } while (p != 1);
    s_box[0] = 0x63u;
    s_box_ready = 1;
}

static uint8_t xtime(uint8_t a)
{
    return (uint8_t)((uint8_t)(a << 1) ^ ((a & 0x80u) ? 0x1Bu : 0u));
}

static void expand_key(uint8_t rk[176], const uint8_t key[16])
{
    memcpy(rk, key, 16);
    uint8_t rcon = 1;
    for (unsigned i = 16; i < 176; i += 4) {
        uint8_t t[4] = { rk[i - 4], rk[i - 3], rk[i - 2], rk[i - 1] };
        if (i % 16u == 0) {
            const uint8_t first = t[0];
            t[0] = (uint8_t)(s_box[t[1]] ^ rcon);
            t[1] = s_box[t[2]];
            t[2] = s_box[t[3]];
            t[3] = s_box[first];
            rcon = xtime(rcon);
        }
        for (unsigned j = 0; j < 4; ++j) {
            rk[i + j] = (uint8_t)(rk[i + j - 16] ^ t[j]);
        }
    }
}

/* SubBytes and ShiftRows in one pass; the state is column-major. */
static void sub_shift(uint8_t s[16])
{
    uint8_t t[16];
    for (unsigned c = 0; c < 4; ++c) {
        for (unsigned r = 0; r < 4; ++r) {
            t[r + 4u * c] = s_box[s[r + 4u * ((c + r) % 4u)]];
        }
    }
    memcpy(s, t, 16);
}

static void mix_columns(uint8_t s[16])
{
    for (unsigned c = 0; c < 4; ++c) {
        uint8_t *a = &s[4u * c];
        const uint8_t a0 = a[0], a1 = a[1], a2 = a[2], a3 = a[3];
        const uint8_t all = (uint8_t)(a0 ^ a1 ^ a2 ^ a3);
        a[0] = (uint8_t)(a0 ^ all ^ xtime((uint8_t)(a0 ^ a1)));
        a[1] = (uint8_t)(a1 ^ all ^ xtime((uint8_t)(a1 ^ a2)));
        a[2] = (uint8_t)(a2 ^ all ^ xtime((uint8_t)(a2 ^ a3)));
        a[3] = (uint8_t)(a3 ^ all ^ xtime((uint8_t)(a3 ^ a0)));
    }
}

void cmac_aes_encrypt(const cmac_key_t *k, const uint8_t in[16], uint8_t out[16])
{
    uint8_t s[16];
    for (unsigned i = 0; i < 16; ++i) {
        s[i] = (uint8_t)(in[i] ^ k->round_keys[i]);
    }
    for (unsigned round = 1; round <= 10; ++round) {
        sub_shift(s);
        if (round < 10) {
            mix_columns(s);
        }
        for (unsigned i = 0; i < 16; ++i) {
            s[i] = (uint8_t)(s[i] ^ k->round_keys[16u * round + i]);
        }
    }
    memcpy(out, s, 16);
}

/* Doubling in GF(2^128), the subkeys' step (RFC 4493, 2.3). */
static void dbl(const uint8_t in[16], uint8_t out[16])
{
    const uint8_t carry = (uint8_t)(in[0] >> 7);
    for (unsigned i = 0; i < 15; ++i) {
        out[i] = (uint8_t)((uint8_t)(in[i] << 1) | (uint8_t)(in[i + 1] >> 7));
    }
    out[15] = (uint8_t)((uint8_t)(in[15] << 1) ^ (carry ? 0x87u : 0u));
}

void cmac_init(cmac_key_t *k, const uint8_t key[CMAC_KEY_LEN])
{
    if (!s_box_ready) {
        make_s_box();
    }
    expand_key(k->round_keys, key);
    const uint8_t zero[16] = { 0 };
    uint8_t l[16];
    cmac_aes_encrypt(k, zero, l);
    dbl(l, k->k1);
    dbl(k->k1, k->k2);
}

void cmac_compute(const cmac_key_t *k, const uint8_t *msg, size_t len, uint8_t tag[CMAC_TAG_LEN])
{
    const size_t blocks = len == 0 ? 1u : (len + 15u) / 16u;
    const int whole = len > 0 && len % 16u == 0;
    uint8_t x[16] = { 0 };
    for (size_t b = 0; b + 1 < blocks; ++b) {
        for (unsigned i = 0; i < 16; ++i) {
            x[i] = (uint8_t)(x[i] ^ msg[16u * b + i]);
        }
        cmac_aes_encrypt(k, x, x);
    }
    uint8_t last[16] = { 0 };
    const size_t rest = len - 16u * (blocks - 1u);
    memcpy(last, msg + 16u * (blocks - 1u), rest);
    if (!whole) {
        last[rest] = 0x80u;
    }
    const uint8_t *sub = whole ? k->k1 : k->k2;
    for (unsigned i = 0; i < 16; ++i) {
        x[i] = (uint8_t)(x[i] ^ last[i] ^ sub[i]);
    }
    cmac_aes_encrypt(k, x, tag);
}

int cmac_verify(const cmac_key_t *k, const uint8_t *msg, size_t len, const uint8_t *tag, size_t tag_len)
{
    if (tag_len == 0 || tag_len > CMAC_TAG_LEN) {
        return 0;
    }
    uint8_t full[CMAC_TAG_LEN];
    cmac_compute(k, msg, len, full);
    uint8_t diff = 0;
    for (size_t i = 0; i < tag_len; ++i) {
        diff = (uint8_t)(diff | (full[i] ^ tag[i]));
    }
    return diff == 0;
}
