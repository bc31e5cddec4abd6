/* can-uart-bridge: the emulated MCU's UART link onto a SocketCAN
 * interface and back, as a USB-CAN adapter joins a board to the bus.
 *
 * QEMU listens on a unix socket for the board's UART0 (docs/mcu.md); the
 * bridge connects to it, decodes the board's slink frames onto the CAN FD
 * interface, and encodes every frame it receives there for the board. A
 * frame that fails slink's checks is dropped and counted, never put on
 * the bus. It ends when the board's side closes (the emulation ended).
 */
#define _GNU_SOURCE
#include <errno.h>
#include <poll.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include "can_link.h"
#include "host_main.h"
#include "slink.h"

#define EXIT_NO_BOARD 4

static void usage(FILE *out)
{
    fprintf(out,
            "usage: can-uart-bridge --socket PATH [--iface NAME] [--connect-timeout-s S] [--quiet]\n"
            "The emulated MCU's UART link (slink frames on QEMU's unix socket PATH) onto a CAN FD\n"
            "interface and back.\n\n"
            "  --socket PATH           QEMU's -chardev socket for the board's UART0 (required)\n"
            "  --iface NAME            CAN FD interface (default vcan0)\n"
            "  --connect-timeout-s S   how long to wait for QEMU's socket (default 30)\n"
            "  --quiet                 no counters on stderr at the end\n"
            "  --help                  this text\n\n"
            "exit codes: 0 the board's side closed, 1 I/O error, 2 bad arguments,\n"
            "            3 no usable CAN interface, 4 QEMU's socket never answered\n");
}

typedef struct {
    const char *socket_path;
    const char *iface;
    double connect_timeout_s;
    int quiet;
} options_t;

static int parse_options(int argc, char **argv, options_t *o)
{
    *o = (options_t){ NULL, "vcan0", 30.0, 0 };
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "--help") == 0) {
            usage(stdout);
            exit(0);
        } else if (strcmp(a, "--quiet") == 0) {
            o->quiet = 1;
        } else if (strcmp(a, "--socket") == 0 && v) {
            o->socket_path = v;
            ++i;
        } else if (strcmp(a, "--iface") == 0 && v) {
            o->iface = v;
            ++i;
        } else if (strcmp(a, "--connect-timeout-s") == 0 && v) {
            char *end = NULL;
            o->connect_timeout_s = strtod(v, &end);
            if (end == v || *end != '\0' || !(o->connect_timeout_s > 0.0 && o->connect_timeout_s <= 3600.0)) {
                fprintf(stderr, "can-uart-bridge: --connect-timeout-s needs 0..3600 s, got '%s'\n", v);
                return -1;
            }
            ++i;
        } else {
            fprintf(stderr, "can-uart-bridge: unknown or incomplete option '%s' (see --help)\n", a);
            return -1;
        }
    }
    if (!o->socket_path) {
        fprintf(stderr, "can-uart-bridge: --socket PATH is required (QEMU's -chardev socket path; see --help)\n");
        return -1;
    }
    if (strlen(o->socket_path) >= sizeof(((struct sockaddr_un *)0)->sun_path)) {
        fprintf(stderr, "can-uart-bridge: --socket path too long for a unix socket: '%s'\n", o->socket_path);
        return -1;
    }
    return 0;
}

/* Connects to QEMU's listening socket, retrying until the timeout. */
static int connect_board(const options_t *o)
{
    const long long give_up = can_link_now_ns() + (long long)(o->connect_timeout_s * 1e9);
    struct sockaddr_un addr;
    memset(&addr, 0, sizeof(addr));
    addr.sun_family = AF_UNIX;
    strcpy(addr.sun_path, o->socket_path);
    for (;;) {
        const int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
        if (fd < 0) {
            return -1;
        }
        if (connect(fd, (const struct sockaddr *)&addr, sizeof(addr)) == 0) {
            return fd;
        }
        close(fd);
        if (host_stop_requested() || can_link_now_ns() > give_up) {
            return -1;
        }
        const struct timespec ts = { 0, 20 * 1000000L };
        nanosleep(&ts, NULL);
    }
}

static int write_all(int fd, const uint8_t *p, size_t n)
{
    while (n > 0) {
        const ssize_t w = write(fd, p, n);
        if (w < 0 && errno == EINTR) {
            continue;
        }
        if (w <= 0) {
            return -1;
        }
        p += w;
        n -= (size_t)w;
    }
    return 0;
}

typedef struct {
    unsigned long to_bus, to_board;
} counts_t;

/* Moves frames both ways until the board's side closes. 0, or -1 on an
 * I/O error. */
static int bridge(int board_fd, can_link_t *can, slink_decoder_t *dec, counts_t *c)
{
    struct pollfd fds[2] = { { board_fd, POLLIN, 0 }, { can->fd, POLLIN, 0 } };
    uint8_t buf[4096];
    while (!host_stop_requested()) {
        if (poll(fds, 2, 200) < 0) {
            if (errno == EINTR) {
                continue;
            }
            return -1;
        }
        if (fds[0].revents & (POLLIN | POLLHUP | POLLERR)) {
            const ssize_t n = read(board_fd, buf, sizeof(buf));
            if (n == 0) {
                return 0;          /* QEMU ended: the node's run is over */
            }
            if (n < 0) {
                if (errno == EINTR) {
                    continue;
                }
                /* A killed emulator resets the stream instead of closing
                 * it: the board's side went away all the same. */
                return errno == ECONNRESET ? 0 : -1;
            }
            bus_frame_t f;
            for (ssize_t i = 0; i < n; ++i) {
                if (slink_decode_byte(dec, buf[i], &f)) {
                    if (can_link_send(can, &f) != 0) {
                        return -1;
                    }
                    ++c->to_bus;
                }
            }
        }
        if (fds[1].revents & POLLIN) {
            bus_frame_t f;
            const int r = can_link_recv(can, &f, can_link_now_ns());
            if (r < 0) {
                return -1;
            }
            if (r == 1) {
                uint8_t wire[SLINK_MAX_ENCODED];
                const size_t len = slink_encode(&f, wire, sizeof(wire));
                if (len > 0) {
                    if (write_all(board_fd, wire, len) != 0) {
                        return 0;  /* the board's side went away mid-write */
                    }
                    ++c->to_board;
                }
            }
        }
    }
    return 0;
}

int main(int argc, char **argv)
{
    options_t o;
    if (parse_options(argc, argv, &o) != 0) {
        return HOST_EXIT_USAGE;
    }
    host_stop_install();
    char err[256];
    can_link_t can;
    const can_link_status_t st = can_link_open(&can, o.iface, err, sizeof(err));
    if (st != CAN_LINK_OK) {
        fprintf(stderr, "can-uart-bridge: %s; fix: 'make vcan', or run it in the VM "
                        "('.venv/bin/biped-hil run --transport socketcan --node m4')\n", err);
        return HOST_EXIT_NO_CAN;
    }
    const int board_fd = connect_board(&o);
    if (board_fd < 0) {
        fprintf(stderr, "can-uart-bridge: no board on '%s' within %.0f s; is QEMU running with "
                        "-chardev socket,path=%s,server=on?\n", o.socket_path, o.connect_timeout_s, o.socket_path);
        can_link_close(&can);
        return EXIT_NO_BOARD;
    }
    slink_decoder_t dec;
    slink_decoder_init(&dec);
    counts_t c = { 0, 0 };
    const int r = bridge(board_fd, &can, &dec, &c);
    if (r != 0) {
        fprintf(stderr, "can-uart-bridge: I/O error: %s\n", strerror(errno));
    }
    if (!o.quiet) {
        fprintf(stderr,
                "can-uart-bridge: %lu frames to %s, %lu to the board; dropped from the board: %u bad CRC, "
                "%u bad length, %u bad id, %u overruns\n",
                c.to_bus, o.iface, c.to_board, (unsigned)dec.bad_crc, (unsigned)dec.bad_length, (unsigned)dec.bad_id,
                (unsigned)dec.overruns);
    }
    close(board_fd);
    can_link_close(&can);
    return r != 0 ? HOST_EXIT_IO : 0;
}
