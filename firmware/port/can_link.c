#define _GNU_SOURCE
#include "can_link.h"

#include <errno.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

long long can_link_now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (long long)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

can_link_status_t can_link_open(can_link_t *link, const char *iface, char *err, unsigned err_len)
{
    link->fd = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (link->fd < 0) {
        snprintf(err, err_len, "this kernel has no SocketCAN (socket(PF_CAN): %s)", strerror(errno));
        return CAN_LINK_NO_KERNEL_CAN;
    }
    struct ifreq ifr;
    memset(&ifr, 0, sizeof(ifr));
    snprintf(ifr.ifr_name, sizeof(ifr.ifr_name), "%s", iface);
    if (ioctl(link->fd, SIOCGIFINDEX, &ifr) < 0) {
        snprintf(err, err_len, "CAN interface '%s' does not exist", iface);
        can_link_close(link);
        return CAN_LINK_NO_IFACE;
    }
    const int ifindex = ifr.ifr_ifindex;
    if (ioctl(link->fd, SIOCGIFMTU, &ifr) < 0 || ifr.ifr_mtu != (int)CANFD_MTU) {
        snprintf(err, err_len, "interface '%s' is not CAN FD (MTU %d, need %d)", iface, ifr.ifr_mtu,
                 (int)CANFD_MTU);
        can_link_close(link);
        return CAN_LINK_NOT_FD;
    }
    const int on = 1;
    /* A deep queue, so a rogue node's burst or the fault gateway's floods do
     * not take the cycle's own frames with them: forced where the process may
     * (root), else capped by net.core.rmem_max. */
    const int rcvbuf = CAN_LINK_RCVBUF_BYTES;
    if (setsockopt(link->fd, SOL_SOCKET, SO_RCVBUFFORCE, &rcvbuf, sizeof(rcvbuf)) < 0) {
        (void)setsockopt(link->fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof(rcvbuf));
    }
    struct sockaddr_can addr;
    memset(&addr, 0, sizeof(addr));
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifindex;
    if (setsockopt(link->fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof(on)) < 0 ||
        bind(link->fd, (struct sockaddr *)&addr, sizeof(addr)) < 0) {
        snprintf(err, err_len, "cannot bind to '%s': %s", iface, strerror(errno));
        can_link_close(link);
        return CAN_LINK_IO_ERROR;
    }
    return CAN_LINK_OK;
}

void can_link_close(can_link_t *link)
{
    if (link->fd >= 0) {
        close(link->fd);
        link->fd = -1;
    }
}

int can_link_send(can_link_t *link, const bus_frame_t *frame)
{
    struct canfd_frame cf;
    memset(&cf, 0, sizeof(cf));
    cf.can_id = frame->id & CAN_SFF_MASK;
    cf.len = frame->len;
    cf.flags = CANFD_BRS;
    memcpy(cf.data, frame->data, frame->len);
    for (;;) {
        const ssize_t n = write(link->fd, &cf, CANFD_MTU);
        if (n == (ssize_t)CANFD_MTU) {
            return 0;
        }
        /* A full socket queue on vcan is back-pressure, not a fault. */
        if (n < 0 && (errno == ENOBUFS || errno == EAGAIN || errno == EINTR)) {
            struct timespec pause = { 0, 50000 };
            nanosleep(&pause, NULL);
            continue;
        }
        return -1;
    }
}

int can_link_recv(can_link_t *link, bus_frame_t *frame, long long deadline_ns)
{
    for (;;) {
        long long left_ns = deadline_ns - can_link_now_ns();
        if (left_ns < 0) {
            left_ns = 0;
        }
        struct timespec ts = { (time_t)(left_ns / 1000000000LL), (long)(left_ns % 1000000000LL) };
        struct pollfd pfd = { link->fd, POLLIN, 0 };
        const int r = ppoll(&pfd, 1, &ts, NULL);
        if (r < 0) {
            if (errno == EINTR) {
                return 0;
            }
            return -1;
        }
        if (r == 0) {
            return 0;
        }
        struct canfd_frame cf;
        const ssize_t n = read(link->fd, &cf, sizeof(cf));
        if (n != (ssize_t)CANFD_MTU && n != (ssize_t)CAN_MTU) {
            return -1;
        }
        if (cf.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) {
            /* Extended, remote and error frames are not part of this bus:
             * hand them on as an unknown ID so they are counted. */
            frame->id = 0xFFFFFFFFu;
            frame->len = 0;
            return 1;
        }
        frame->id = cf.can_id & CAN_SFF_MASK;
        frame->len = cf.len > BUS_FRAME_MAX_LEN ? (uint8_t)BUS_FRAME_MAX_LEN : cf.len;
        memcpy(frame->data, cf.data, frame->len);
        return 1;
    }
}
