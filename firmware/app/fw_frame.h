/* A CAN FD frame as the node logic sees it: no socket, no timestamps. */
#ifndef BIPED_APP_FW_FRAME_H
#define BIPED_APP_FW_FRAME_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define FW_FRAME_MAX_LEN 64u

typedef struct {
    uint32_t id;          /* 11-bit standard identifier */
    uint8_t len;          /* payload bytes, a valid CAN FD length */
    uint8_t data[FW_FRAME_MAX_LEN];
} fw_frame_t;

#ifdef __cplusplus
}
#endif

#endif /* BIPED_APP_FW_FRAME_H */
