/* biped-fw: the node on a Linux host board, talking SocketCAN.
 *
 * A port of fw_loop: the bus is can_link, the clock CLOCK_MONOTONIC, the
 * pacing (--realtime) a 1 kHz timerfd. Processes, files and the command
 * line's own options (--iface, --realtime, --stats) are this file's only.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include "can_link.h"
#include "fw_loop.h"
#include "fw_options.h"
#include "fw_params.h"
#include "host_main.h"
#include "key_file.h"

typedef struct {
    const char *iface;
    const char *stats_path;
    int realtime;
    can_link_t link;
    int timer_fd;
    int quiet;
} linux_port_t;

static void put_stdout(void *ctx, const char *text)
{
    (void)ctx;
    fputs(text, stdout);
}

static void usage(void)
{
    fw_config_t defaults;
    fw_config_default(&defaults);
    printf("usage: biped-fw [options]\n"
           "The biped controller on SocketCAN: SYNC master of a 1 kHz cycle (CAN FD).\n\n"
           "  --iface NAME          CAN FD interface (default vcan0)\n"
           "  --realtime            next SYNC on a 1 kHz timer (default: lockstep, next SYNC as soon\n"
           "                        as cycle k is answered)\n"
           "  --stats FILE          write final counters and state as JSON at exit\n"
           "%s", fw_node_options_help);
    fw_options_write_help(&defaults, put_stdout, NULL);
    printf("  --help                this text\n\n"
           "exit codes: 0 ran to the end, 1 bus I/O error, 2 bad arguments,\n"
           "            3 no usable CAN interface, 4 no device answered the first SYNC,\n"
           "            5 every device went silent mid-run (SAFE latched: the plant is gone)\n");
}

static int port_option(void *ctx, const char *name, const char *value, char *err, size_t err_len)
{
    linux_port_t *p = ctx;
    if (strcmp(name, "--realtime") == 0) {
        p->realtime = 1;
        return 1;
    }
    const char **dest = strcmp(name, "--iface") == 0 ? &p->iface : strcmp(name, "--stats") == 0 ? &p->stats_path : NULL;
    if (!dest) {
        return 0;
    }
    if (!value) {
        snprintf(err, err_len, "%s needs a value", name);
        return -1;
    }
    *dest = value;
    return 2;
}

static int port_send(void *ctx, const bus_frame_t *f)
{
    return can_link_send(&((linux_port_t *)ctx)->link, f);
}

static int port_recv(void *ctx, bus_frame_t *f, int64_t deadline_us)
{
    if (host_stop_requested()) {
        return FW_PORT_STOP;
    }
    const int r = can_link_recv(&((linux_port_t *)ctx)->link, f, (long long)deadline_us * 1000LL);
    return r < 0 ? FW_PORT_ERROR : r;
}

static int64_t port_now_us(void *ctx)
{
    (void)ctx;
    return (int64_t)(can_link_now_ns() / 1000LL);
}

static int port_idle(void *ctx, const fw_loop_t *loop)
{
    linux_port_t *p = ctx;
    if (!p->quiet && loop->k % 1000 == 0) {
        fprintf(stderr, "biped-fw: t=%.1f s state=%d faults=0x%x\n", (double)loop->k * 1e-3, (int)loop->app->state,
                (unsigned)loop->app->faults);
    }
    uint64_t expirations;
    if (p->realtime && read(p->timer_fd, &expirations, sizeof(expirations)) < 0 && errno != EINTR) {
        return FW_LOOP_STOP;
    }
    return host_stop_requested() ? FW_LOOP_STOP : FW_LOOP_GO;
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

static int start_timer(linux_port_t *p)
{
    p->timer_fd = -1;
    if (!p->realtime) {
        return 0;
    }
    p->timer_fd = timerfd_create(CLOCK_MONOTONIC, 0);
    struct itimerspec its = { { 0, 1000000L }, { 0, 1000000L } };
    if (p->timer_fd < 0 || timerfd_settime(p->timer_fd, 0, &its, NULL) != 0) {
        fprintf(stderr, "biped-fw: cannot start the 1 kHz timer: %s\n", strerror(errno));
        return -1;
    }
    return 0;
}

/* The loop's end in one line on stderr; the exit code. */
static int report_end(const linux_port_t *p, const fw_loop_t *loop, int rc, const fw_loop_opts_t *o)
{
    if (rc == FW_EXIT_NO_DEVICES) {
        fprintf(stderr, "biped-fw: no device answered SYNC within %.1f s on '%s'; is biped-sim running on the "
                        "same interface?\n", (double)o->boot_timeout_ms * 1e-3, p->iface);
    } else if (rc == FW_EXIT_DEVICES_LOST) {
        fprintf(stderr, "biped-fw: every device silent for %u cycles (cycle %lld): SAFE latched after %u, "
                        "exiting; is biped-sim still running on '%s'?\n", (unsigned)fw_loop_lost_after(loop),
                (long long)loop->k - 1, (unsigned)loop->app->params.watchdog_cycles, p->iface);
    } else if (rc == FW_EXIT_IO) {
        fprintf(stderr, "biped-fw: bus I/O error on '%s': %s\n", p->iface, strerror(errno));
    }
    return rc;
}

/* --list-params: the rows as a JSON list, one per line, as biped-sim's. */
static void list_params(void)
{
    fw_config_t defaults;
    fw_options_defaults(&defaults);
    fw_param_t p;
    for (size_t i = 0; fw_param_at(i, &p); ++i) {
        char entry[320];
        fw_param_format_json(&p, &defaults, entry, sizeof(entry));
        printf("%s%s%s\n", i == 0 ? "[" : " ", entry, i + 1 == fw_params_count() ? "]" : ",");
    }
}

static void write_stats(const char *path, const fw_app_t *app, long long wall_ns)
{
    FILE *f = path ? fopen(path, "w") : NULL;
    if (path && !f) {
        fprintf(stderr, "biped-fw: cannot write stats to '%s': %s\n", path, strerror(errno));
    }
    if (!f) {
        return;
    }
    char members[512];
    static char params[8192];
    fw_config_t defaults;
    fw_options_defaults(&defaults);
    fw_app_format_stats(app, members, sizeof(members));
    fw_params_format_changed(&app->params, &defaults, params, sizeof(params));
    fprintf(f, "{%s, %s, \"wall_s\": %.6f}\n", members, params, (double)wall_ns * 1e-9);
    fclose(f);
}

/* The options, the node and its key: 0, or the exit code. */
static int set_up(int argc, char **argv, linux_port_t *p, fw_node_options_t *o, fw_app_t *app)
{
    char err[320];
    const int r = fw_options_parse(o, argc, argv, port_option, p, err, sizeof(err));
    if (r == 1) {
        usage();
        exit(0);
    }
    uint8_t key[FW_KEY_LEN];
    if (r != 0 || (o->key_path && key_file_read(o->key_path, key, err, sizeof(err)) != 0)) {
        fprintf(stderr, "biped-fw: %s\n", err);
        return HOST_EXIT_USAGE;
    }
    o->loop.realtime = p->realtime;
    p->quiet = o->quiet;
    fw_app_init(app, &o->cfg);
    if (o->key_path) {
        fw_app_set_key(app, key);
        memset(key, 0, sizeof(key));
    }
    return 0;
}

int main(int argc, char **argv)
{
    static linux_port_t p = { "vcan0", NULL, 0, { -1 }, -1, 0 };
    static fw_node_options_t o;
    static fw_app_t app;
    const int bad = set_up(argc, argv, &p, &o, &app);
    if (bad == 0 && o.list_params) {
        list_params();
    }
    if (bad != 0 || o.check || o.list_params) {
        return bad;
    }
    host_stop_install();
    if (open_bus(&p.link, p.iface) != 0) {
        return HOST_EXIT_NO_CAN;
    }
    if (start_timer(&p) != 0) {
        return HOST_EXIT_IO;
    }
    const fw_port_t port = { &p, port_send, port_recv, port_now_us, port_idle, NULL };
    fw_loop_t loop;
    fw_loop_init(&loop, &app, &port, &o.loop);
    const long long t0_ns = can_link_now_ns();
    const int rc = report_end(&p, &loop, fw_loop_run(&loop), &o.loop);
    write_stats(p.stats_path, &app, can_link_now_ns() - t0_ns);
    can_link_close(&p.link);
    return rc;
}
