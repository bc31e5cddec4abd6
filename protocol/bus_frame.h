/* A CAN FD frame as every layer sees it, without a socket or a timestamp:
 * the node logic, the link codecs (slink), the ports and the harness's C
 * tools. The lowest layer, protocol/, is its home so that all reach down. */
#ifndef BIPED_PROTOCOL_BUS_FRAME_H
#define BIPED_PROTOCOL_BUS_FRAME_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define BUS_FRAME_MAX_LEN 64u

typedef struct {
    uint32_t id;          /* 11-bit standard identifier */
    uint8_t len;          /* payload bytes, a valid CAN FD length */
    uint8_t data[BUS_FRAME_MAX_LEN];
} bus_frame_t;

#ifdef __cplusplus
}
#endif

#endif /* BIPED_PROTOCOL_BUS_FRAME_H */
