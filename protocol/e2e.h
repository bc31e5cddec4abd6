/* E2E protection shared by every node on the bus (protocol layer).
 *
 * Byte 0 of each frame is a CRC-8 (SAE J1850: poly 0x1D, init 0xFF, final
 * xor 0xFF) over the two bytes of the 11-bit CAN ID (low byte first) and
 * payload bytes 1..len-1. Mixing the ID in means a payload that is valid for
 * one frame is never accepted under another ID of the same length.
 */
#ifndef BIPED_PROTOCOL_E2E_H
#define BIPED_PROTOCOL_E2E_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

uint8_t e2e_crc8(uint32_t can_id, const uint8_t *data, size_t len);
/* Writes the CRC into data[0]. len >= 1. */
void e2e_seal(uint32_t can_id, uint8_t *data, size_t len);
/* 1 when data[0] matches the CRC of the rest. */
int e2e_check(uint32_t can_id, const uint8_t *data, size_t len);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_PROTOCOL_E2E_H */
