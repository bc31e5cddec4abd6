#include "slink.h"

#include <string.h>

#define FLAG 0x7Eu
#define ESC 0x7Du
#define ESC_XOR 0x20u
#define HEADER 3u     /* id_lo id_hi len */
#define TRAILER 2u    /* crc_lo crc_hi */

uint16_t slink_crc16(const uint8_t *data, size_t n)
{
    /* CRC-16/CCITT-FALSE: poly 0x1021, init 0xFFFF, no reflection. Bitwise:
     * a frame is at most 69 bytes, and this runs once per frame. */
    uint16_t crc = 0xFFFFu;
    for (size_t i = 0; i < n; ++i) {
        crc = (uint16_t)(crc ^ (uint16_t)(data[i] << 8));
        for (int b = 0; b < 8; ++b) {
            crc = (crc & 0x8000u) ? (uint16_t)((crc << 1) ^ 0x1021u) : (uint16_t)(crc << 1);
        }
    }
    return crc;
}

int slink_valid_len(unsigned len)
{
    return len <= 8u || len == 12u || len == 16u || len == 20u || len == 24u || len == 32u || len == 48u ||
           len == 64u;
}

static size_t put_escaped(uint8_t byte, uint8_t *out, size_t at)
{
    if (byte == FLAG || byte == ESC) {
        out[at++] = ESC;
        out[at++] = (uint8_t)(byte ^ ESC_XOR);
    } else {
        out[at++] = byte;
    }
    return at;
}

size_t slink_encode(const bus_frame_t *frame, uint8_t *out, size_t out_len)
{
    if (frame->id > 0x7FFu || !slink_valid_len(frame->len) || out_len < SLINK_MAX_ENCODED) {
        return 0;
    }
    uint8_t raw[HEADER + BUS_FRAME_MAX_LEN + TRAILER];
    raw[0] = (uint8_t)(frame->id & 0xFFu);
    raw[1] = (uint8_t)(frame->id >> 8);
    raw[2] = frame->len;
    memcpy(&raw[HEADER], frame->data, frame->len);
    const uint16_t crc = slink_crc16(raw, HEADER + frame->len);
    raw[HEADER + frame->len] = (uint8_t)(crc & 0xFFu);
    raw[HEADER + frame->len + 1u] = (uint8_t)(crc >> 8);
    size_t at = 0;
    out[at++] = FLAG;
    for (size_t i = 0; i < HEADER + frame->len + TRAILER; ++i) {
        at = put_escaped(raw[i], out, at);
    }
    out[at++] = FLAG;
    return at;
}

void slink_decoder_init(slink_decoder_t *d)
{
    memset(d, 0, sizeof(*d));
}

/* The bytes between two flags: a frame, or a counted reason it is not. */
static int finish(slink_decoder_t *d, bus_frame_t *frame)
{
    if (d->overflow) {
        ++d->overruns;
        return 0;
    }
    if (d->n == 0) {
        return 0;     /* back-to-back flags: the end of one frame, the start of the next */
    }
    if (d->n < HEADER + TRAILER || d->n != HEADER + (size_t)d->buf[2] + TRAILER || !slink_valid_len(d->buf[2])) {
        ++d->bad_length;
        return 0;
    }
    const size_t body = HEADER + d->buf[2];
    const uint16_t crc = (uint16_t)(d->buf[body] | (d->buf[body + 1u] << 8));
    if (crc != slink_crc16(d->buf, body)) {
        ++d->bad_crc;
        return 0;
    }
    const uint32_t id = (uint32_t)d->buf[0] | ((uint32_t)d->buf[1] << 8);
    if (id > 0x7FFu) {
        ++d->bad_id;
        return 0;
    }
    frame->id = id;
    frame->len = d->buf[2];
    memcpy(frame->data, &d->buf[HEADER], frame->len);
    ++d->frames;
    return 1;
}

int slink_decode_byte(slink_decoder_t *d, uint8_t byte, bus_frame_t *frame)
{
    if (byte == FLAG) {
        const int got = finish(d, frame);
        d->n = 0;
        d->escaped = 0;
        d->overflow = 0;
        return got;
    }
    if (byte == ESC) {
        d->escaped = 1;
        return 0;
    }
    if (d->escaped) {
        byte = (uint8_t)(byte ^ ESC_XOR);
        d->escaped = 0;
    }
    if (d->n < sizeof(d->buf)) {
        d->buf[d->n++] = byte;
    } else {
        d->overflow = 1;
    }
    return 0;
}
