/* Linux SocketCAN link of the controller board (raw socket, CAN FD). */
#ifndef BIPED_PORT_CAN_LINK_H
#define BIPED_PORT_CAN_LINK_H

#include "bus_frame.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum {
    CAN_LINK_OK = 0,
    CAN_LINK_NO_KERNEL_CAN,   /* socket(PF_CAN) unsupported */
    CAN_LINK_NO_IFACE,
    CAN_LINK_NOT_FD,          /* interface MTU is classic CAN */
    CAN_LINK_IO_ERROR
} can_link_status_t;

#define CAN_LINK_RCVBUF_BYTES (4 << 20)

typedef struct {
    int fd;
} can_link_t;

can_link_status_t can_link_open(can_link_t *link, const char *iface, char *err, unsigned err_len);
void can_link_close(can_link_t *link);
int can_link_send(can_link_t *link, const bus_frame_t *frame);
/* Waits until *deadline_ns (CLOCK_MONOTONIC) for one frame: 1 got one,
 * 0 timed out, -1 error. */
int can_link_recv(can_link_t *link, bus_frame_t *frame, long long deadline_ns);
long long can_link_now_ns(void);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_PORT_CAN_LINK_H */
