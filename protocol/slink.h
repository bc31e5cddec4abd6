/* slink: CAN FD frames over a byte stream (a UART), as a USB-CAN adapter
 * carries them between a board and SocketCAN.
 *
 * One frame on the wire:
 *     0x7E | escaped( id_lo id_hi len data[len] crc_lo crc_hi ) | 0x7E
 * id the 11-bit identifier, len a CAN FD length (0..8, 12, 16, 20, 24, 32,
 * 48, 64), crc the CRC-16/CCITT-FALSE of id..data. Inside a frame 0x7E and
 * 0x7D go as 0x7D followed by the byte XOR 0x20, so a flag byte always
 * starts or ends a frame: a receiver that lost bytes, or starts in the
 * middle of a frame, is back in step at the next flag. A frame that fails
 * its length or CRC check is dropped and counted, never delivered.
 *
 * Pure: no I/O, no allocation; the caller moves the bytes.
 */
#ifndef BIPED_PROTOCOL_SLINK_H
#define BIPED_PROTOCOL_SLINK_H

#include <stddef.h>
#include <stdint.h>

#include "bus_frame.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The longest encoded frame: both flags and every byte escaped. */
#define SLINK_MAX_ENCODED (2u + 2u * (2u + 1u + BUS_FRAME_MAX_LEN + 2u))

typedef struct {
    uint8_t buf[2u + 1u + BUS_FRAME_MAX_LEN + 2u];   /* the unescaped bytes since the last flag */
    size_t n;
    int escaped;          /* the last byte was 0x7D */
    int overflow;         /* more bytes than a frame holds since the last flag */
    /* Counters since slink_decoder_init. */
    uint32_t frames;      /* delivered */
    uint32_t bad_crc;     /* dropped: CRC mismatch */
    uint32_t bad_length;  /* dropped: too short, a length no CAN FD frame has, or bytes left over */
    uint32_t bad_id;      /* dropped: an identifier beyond 11 bits */
    uint32_t overruns;    /* dropped: longer than any frame */
} slink_decoder_t;

uint16_t slink_crc16(const uint8_t *data, size_t n);
/* 1 for a length a CAN FD frame can have. */
int slink_valid_len(unsigned len);

/* Encodes one frame into out (at least SLINK_MAX_ENCODED bytes); returns
 * the bytes written, 0 for a frame with an invalid id or length. */
size_t slink_encode(const bus_frame_t *frame, uint8_t *out, size_t out_len);

void slink_decoder_init(slink_decoder_t *d);
/* Feeds one received byte; returns 1 when it completed a good frame
 * (written to *frame), 0 otherwise. */
int slink_decode_byte(slink_decoder_t *d, uint8_t byte, bus_frame_t *frame);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_PROTOCOL_SLINK_H */
