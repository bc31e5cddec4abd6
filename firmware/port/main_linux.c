/* biped-fw: the controller on a Linux host board, talking SocketCAN.
 *
 * This is the only file of the firmware that knows about processes, clocks
 * and command lines; the cycle itself is fw_app's.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <getopt.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include "can_link.h"
#include "host_main.h"
#include "key_file.h"
#include "fw_app.h"
#include "fw_options.h"

#define CYCLE_NS 1000000LL
#define EXIT_NO_DEVICES 4
#define SILENT_REALTIME_CYCLES 1000u   /* one second of silence, in real time, is a plant gone */

typedef struct {
    const char *iface;
    long long cycles;           /* < 0: run until a signal */
    int realtime;
    long fb_timeout_ms;
    double boot_timeout_s;
    int autostart;
    const char *stats_path;
    int quiet;
    int check;                  /* --check: the options checked, nothing run */
    fw_config_t cfg;            /* the controller options (fw_options.h) applied */
    int key_set;
    uint8_t key[FW_KEY_LEN];    /* --key FILE: FW_CMD's AES-128 key */
} options_t;

static void usage(FILE *out)
{
    fprintf(out,
            "usage: biped-fw [options]\n"
            "The biped controller on SocketCAN: SYNC master of a 1 kHz cycle (CAN FD).\n\n"
            "  --iface NAME          CAN FD interface (default vcan0)\n"
            "  --duration S          run S seconds of control time, then exit (default: until SIGINT)\n"
            "  --cycles N            run N control cycles, then exit\n"
            "  --realtime            next SYNC on a 1 kHz timer (default: lockstep, next SYNC as soon\n"
            "                        as cycle k is answered)\n"
            "  --fb-timeout-ms N     lockstep: how long to wait for a cycle's feedback (default 200)\n"
            "  --boot-timeout-s S    how long to wait for the devices' first answer (default 10)\n"
            "  --no-autostart        stay in STANDBY until FW_CMD says STAND\n"
            "  --stats FILE          write final counters and state as JSON at exit\n"
            "  --key FILE            FW_CMD's AES-128 key, 32 hex digits, in a file of mode 0600\n"
            "                        (biped-hil keygen FILE); without it no FW_CMD is taken\n"
            "  --quiet               no progress on stderr\n"
            "  --check               check the options and exit (0: they hold, 2: a message says why)\n"
            "%s"
            "  --help                this text\n\n"
            "exit codes: 0 ran to the end, 1 bus I/O error, 2 bad arguments,\n"
            "            3 no usable CAN interface, 4 no device answered the first SYNC,\n"
            "            5 every device went silent mid-run (SAFE latched: the plant is gone)\n",
            fw_options_help);
}

static int parse_number(const char *text, double *out)
{
    char *end = NULL;
    errno = 0;
    *out = strtod(text, &end);
    return errno == 0 && end != text && *end == '\0';
}

/* Applies every controller option in argv (each takes one value) and removes
 * it, leaving the port's own options; then checks the settings that hold
 * together. 0, or -1 after a message naming the bad option. */
static int take_controller_options(int *argc, char **argv, fw_config_t *cfg)
{
    char err[160];
    int out = 1;
    for (int i = 1; i < *argc; ++i) {
        const int r = fw_options_apply(cfg, argv[i], i + 1 < *argc ? argv[i + 1] : NULL, err, sizeof(err));
        if (r < 0) {
            fprintf(stderr, "biped-fw: %s\n", err);
            return -1;
        }
        if (r == 1) {
            ++i;          /* its value */
            continue;
        }
        argv[out++] = argv[i];
    }
    *argc = out;
    argv[out] = NULL;
    if (fw_options_finish(cfg, err, sizeof(err)) != 0) {
        fprintf(stderr, "biped-fw: %s\n", err);
        return -1;
    }
    return 0;
}

static int parse_options(int argc, char **argv, options_t *o)
{
    static const struct option longopts[] = {
        { "iface", required_argument, 0, 'i' },       { "duration", required_argument, 0, 'd' },
        { "cycles", required_argument, 0, 'c' },      { "realtime", no_argument, 0, 'r' },
        { "fb-timeout-ms", required_argument, 0, 't' }, { "boot-timeout-s", required_argument, 0, 'b' },
        { "no-autostart", no_argument, 0, 'n' },      { "stats", required_argument, 0, 's' },
        { "quiet", no_argument, 0, 'q' },             { "help", no_argument, 0, 'h' },
        { "key", required_argument, 0, 'k' },         { "check", no_argument, 0, 'C' },
        { 0, 0, 0, 0 },
    };
    *o = (options_t){ "vcan0", -1, 0, 200, 10.0, 1, NULL, 0, 0, { 0 }, 0, { 0 } };
    fw_config_default(&o->cfg);
    int index = 0;
    int c;
    double v;
    /* The controller's options first, by fw_options (their one home, shared
     * with biped-inproc); what remains is the port's own, for getopt. */
    if (take_controller_options(&argc, argv, &o->cfg) != 0) {
        return -1;
    }
    opterr = 0;
    while ((c = getopt_long(argc, argv, "", longopts, &index)) != -1) {
        switch (c) {
        case 'i': o->iface = optarg; break;
        case 'd':
            if (!parse_number(optarg, &v) || v <= 0.0 || v > 1.0e6) {
                fprintf(stderr, "biped-fw: --duration needs seconds > 0, got '%s'\n", optarg);
                return -1;
            }
            o->cycles = (long long)(v * 1000.0 + 0.5);
            break;
        case 'c':
            if (!parse_number(optarg, &v) || v < 1.0 || v > 1.0e9) {
                fprintf(stderr, "biped-fw: --cycles needs an integer >= 1, got '%s'\n", optarg);
                return -1;
            }
            o->cycles = (long long)v;
            break;
        case 'r': o->realtime = 1; break;
        case 't':
            if (!parse_number(optarg, &v) || v < 1.0 || v > 60000.0) {
                fprintf(stderr, "biped-fw: --fb-timeout-ms needs 1..60000, got '%s'\n", optarg);
                return -1;
            }
            o->fb_timeout_ms = (long)v;
            break;
        case 'b':
            if (!parse_number(optarg, &v) || v <= 0.0 || v > 3600.0) {
                fprintf(stderr, "biped-fw: --boot-timeout-s needs 0..3600 s, got '%s'\n", optarg);
                return -1;
            }
            o->boot_timeout_s = v;
            break;
        case 'n': o->autostart = 0; break;
        case 's': o->stats_path = optarg; break;
        case 'q': o->quiet = 1; break;
        case 'k': {
            char err[320];
            if (key_file_read(optarg, o->key, err, sizeof(err)) != 0) {
                fprintf(stderr, "biped-fw: %s\n", err);
                return -1;
            }
            o->key_set = 1;
            break;
        }
        case 'h': usage(stdout); exit(0);
        case 'C': o->check = 1; break;
        default:
            fprintf(stderr, "biped-fw: unknown or incomplete option '%s' (see --help)\n", argv[optind - 1]);
            return -1;
        }
    }
    if (optind < argc) {
        fprintf(stderr, "biped-fw: unexpected argument '%s' (see --help)\n", argv[optind]);
        return -1;
    }
    return 0;
}

static int send_all(can_link_t *link, const fw_frame_t *frames, size_t n)
{
    for (size_t i = 0; i < n; ++i) {
        if (can_link_send(link, &frames[i]) != 0) {
            return -1;
        }
    }
    return 0;
}

/* Receives until every device answered or the deadline passed. */
static int collect_feedback(can_link_t *link, fw_app_t *app, long long deadline_ns)
{
    fw_frame_t f;
    while (!fw_app_feedback_complete(app) && !host_stop_requested()) {
        const int r = can_link_recv(link, &f, deadline_ns);
        if (r < 0) {
            return -1;
        }
        if (r == 0) {
            break;
        }
        fw_app_rx(app, &f);
    }
    return 0;
}

/* Cycle 0 doubles as the boot handshake: SYNC(0) is repeated until every
 * device answers. The plant answers a repeated SYNC with the same feedback
 * and does not step again, so this does not disturb lockstep. */
static int boot(can_link_t *link, fw_app_t *app, const options_t *o, const fw_frame_t *sync0)
{
    const long long give_up = can_link_now_ns() + (long long)(o->boot_timeout_s * 1e9);
    /* SYNC(0) again every 100 ms until the devices answer; in lockstep no
     * sooner than the feedback wait, so that devices that are up but slow
     * (a busy machine) answer once, as in-process, not once per repeat. */
    const long long repeat_ms = o->realtime || o->fb_timeout_ms < 100 ? 100 : o->fb_timeout_ms;
    while (!host_stop_requested()) {
        if (send_all(link, sync0, 1) != 0) {
            return -1;
        }
        if (collect_feedback(link, app, can_link_now_ns() + repeat_ms * 1000000LL) != 0) {
            return -1;
        }
        if (fw_app_feedback_complete(app)) {
            return 0;
        }
        if (can_link_now_ns() > give_up) {
            return 1;
        }
    }
    return 0;
}

static void write_stats(const options_t *o, const fw_app_t *app, long long wall_ns)
{
    if (!o->stats_path) {
        return;
    }
    FILE *f = fopen(o->stats_path, "w");
    if (!f) {
        fprintf(stderr, "biped-fw: cannot write stats to '%s': %s\n", o->stats_path, strerror(errno));
        return;
    }
    char members[512];
    fw_app_format_stats(app, members, sizeof(members));
    fprintf(f, "{%s, \"wall_s\": %.6f}\n", members, (double)wall_ns * 1e-9);
    fclose(f);
}

/* The bus, or the reason and its fix on stderr: HOST_EXIT_NO_CAN. */
static int open_bus(can_link_t *link, const char *iface)
{
    char err[256];
    const can_link_status_t st = can_link_open(link, iface, err, sizeof(err));
    if (st == CAN_LINK_NO_KERNEL_CAN) {
        fprintf(stderr, "biped-fw: %s; fix: run it in the VM, '.venv/bin/biped-hil run --transport socketcan' "
                        "boots one on hosts without CAN\n", err);
    } else if (st == CAN_LINK_NO_IFACE || st == CAN_LINK_NOT_FD) {
        fprintf(stderr, "biped-fw: %s; fix: 'make vcan' (creates vcan0 as CAN FD where the vcan module "
                        "exists), or the VM runner '.venv/bin/biped-hil run --transport socketcan'\n", err);
    } else if (st != CAN_LINK_OK) {
        fprintf(stderr, "biped-fw: %s\n", err);
    }
    return st == CAN_LINK_OK ? 0 : HOST_EXIT_NO_CAN;
}

/* One cycle's bus side after fw_app_begin_cycle: the boot handshake in
 * cycle 0, else SYNC out and the feedback in. 0, or the exit code. */
static int exchange(can_link_t *link, fw_app_t *app, const options_t *o, const fw_frame_t *sync, long long k)
{
    if (k == 0) {
        const int b = boot(link, app, o, sync);
        if (b != 0) {
            fprintf(stderr, b > 0 ? "biped-fw: no device answered SYNC within %.1f s on '%s'; is "
                                    "biped-sim running on the same interface?\n"
                                  : "biped-fw: bus I/O error during boot (%.1f s, %s)\n",
                    o->boot_timeout_s, o->iface);
            return b > 0 ? EXIT_NO_DEVICES : HOST_EXIT_IO;
        }
        return 0;
    }
    if (send_all(link, sync, 1) != 0) {
        return HOST_EXIT_IO;
    }
    /* Real time: leave 20 % of the period for the computation and the
     * command frames. */
    const long long deadline_ns =
        can_link_now_ns() + (o->realtime ? CYCLE_NS * 8 / 10 : o->fb_timeout_ms * 1000000LL);
    return collect_feedback(link, app, deadline_ns) != 0 ? HOST_EXIT_IO : 0;
}

/* Every device silent long enough that the plant is gone: the message, and 1.
 * In real time a plant slower than the clock misses whole cycles by design, so
 * silence must last longer; in lockstep each missed cycle waited the timeout. */
static int devices_lost(const fw_app_t *app, const options_t *o, long long k)
{
    const uint32_t lost_after = o->realtime ? SILENT_REALTIME_CYCLES : 2u * app->cfg.watchdog_cycles;
    if (fw_app_silent_cycles(app) < lost_after) {
        return 0;
    }
    fprintf(stderr, "biped-fw: every device silent for %u cycles (cycle %lld): SAFE latched after %u, "
                    "exiting; is biped-sim still running on '%s'?\n", (unsigned)lost_after, k,
            (unsigned)app->cfg.watchdog_cycles, o->iface);
    return 1;
}

/* The node's cycles until the end, a signal, or a reason to stop: the
 * exit code. */
static int run(can_link_t *link, fw_app_t *app, const options_t *o, int timer_fd)
{
    fw_frame_t out[8];
    fw_frame_t sync;
    for (long long k = 0; !host_stop_requested() && (o->cycles < 0 || k < o->cycles); ++k) {
        fw_app_begin_cycle(app, &sync);
        const int rc = exchange(link, app, o, &sync, k);
        if (rc != 0) {
            return rc;
        }
        const size_t n = fw_app_end_cycle(app, out, sizeof(out) / sizeof(out[0]));
        if (send_all(link, out, n) != 0) {
            return HOST_EXIT_IO;
        }
        if (devices_lost(app, o, k)) {
            return FW_EXIT_DEVICES_LOST;
        }
        if (!o->quiet && k % 1000 == 0) {
            fprintf(stderr, "biped-fw: t=%.1f s state=%d faults=0x%x\n", (double)k * 1e-3, (int)app->state,
                    (unsigned)app->faults);
        }
        if (o->realtime) {
            uint64_t expirations;
            if (read(timer_fd, &expirations, sizeof(expirations)) < 0 && errno != EINTR) {
                return HOST_EXIT_IO;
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
    if (o.check) {
        return 0;
    }
    host_stop_install();
    can_link_t link;
    if (open_bus(&link, o.iface) != 0) {
        return HOST_EXIT_NO_CAN;
    }

    fw_config_t cfg = o.cfg;
    cfg.autostart = o.autostart;
    static fw_app_t app;
    fw_app_init(&app, &cfg);
    if (o.key_set) {
        fw_app_set_key(&app, o.key);
        memset(o.key, 0, sizeof(o.key));
    }

    int timer_fd = -1;
    if (o.realtime) {
        timer_fd = timerfd_create(CLOCK_MONOTONIC, 0);
        struct itimerspec its = { { 0, CYCLE_NS }, { 0, CYCLE_NS } };
        if (timer_fd < 0 || timerfd_settime(timer_fd, 0, &its, NULL) != 0) {
            fprintf(stderr, "biped-fw: cannot start the 1 kHz timer: %s\n", strerror(errno));
            return HOST_EXIT_IO;
        }
    }

    const long long t0_ns = can_link_now_ns();
    const int rc = run(&link, &app, &o, timer_fd);
    if (rc == HOST_EXIT_IO) {
        fprintf(stderr, "biped-fw: bus I/O error on '%s': %s\n", o.iface, strerror(errno));
    }
    write_stats(&o, &app, can_link_now_ns() - t0_ns);
    can_link_close(&link);
    return rc;
}
