/* cmac_: AES-128-CMAC (NIST SP 800-38B, RFC 4493), the authenticator of
 * FW_CMD (docs/protocol.md, "Authenticated commands"). Small and table-light
 * for the node: the S-box is computed once, the round keys and subkeys
 * are derived once per key. No allocation, no I/O. */
#ifndef BIPED_PROTOCOL_CMAC_H
#define BIPED_PROTOCOL_CMAC_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define CMAC_KEY_LEN 16u
#define CMAC_TAG_LEN 16u

typedef struct {
    uint8_t round_keys[176];    /* AES-128's 11 round keys */
    uint8_t k1[16], k2[16];     /* CMAC's subkeys for whole and padded last blocks */
} cmac_key_t;

void cmac_init(cmac_key_t *k, const uint8_t key[CMAC_KEY_LEN]);
/* The full 16-byte tag of msg. */
void cmac_compute(const cmac_key_t *k, const uint8_t *msg, size_t len, uint8_t tag[CMAC_TAG_LEN]);
/* 1 if the first tag_len bytes of msg's tag equal `tag`, in time that does
 * not depend on where they differ; 0 otherwise (and for tag_len 0 or > 16). */
int cmac_verify(const cmac_key_t *k, const uint8_t *msg, size_t len, const uint8_t *tag, size_t tag_len);
/* One AES-128 block, for the known-answer test. */
void cmac_aes_encrypt(const cmac_key_t *k, const uint8_t in[16], uint8_t out[16]);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_PROTOCOL_CMAC_H */
