#include "fw_loop.h"

#include <stddef.h>

/* SYNC(0) is repeated at least this often until the devices answer. */
#define FW_BOOT_REPEAT_MS 100u
/* Frames a complete cycle still takes without waiting. */
#define FW_LOOP_DRAIN_MAX 64u
/* In real time a plant slower than the clock misses whole cycles by design,
 * so the silence that ends the run is one second of them, not the watchdog's. */
#define FW_REALTIME_SILENCE_S R(1.0f)

void fw_loop_opts_default(fw_loop_opts_t *o)
{
    o->cycles = -1;
    o->fb_timeout_ms = 200u;
    o->boot_timeout_ms = 10000u;
    o->realtime = 0;
}

void fw_loop_init(fw_loop_t *loop, fw_app_t *app, const fw_port_t *port, const fw_loop_opts_t *opts)
{
    loop->app = app;
    loop->port = port;
    loop->opts = *opts;
    loop->k = 0;
    loop->cost_ticks = 0u;
    loop->lost_after = opts->realtime ? (uint32_t)(FW_REALTIME_SILENCE_S / app->cfg.dt_s + R(0.5f)) : 0u;
    loop->stopping = 0;
}

uint32_t fw_loop_lost_after(const fw_loop_t *l)
{
    return l->lost_after != 0u ? l->lost_after : 2u * l->app->params.watchdog_cycles;
}

static uint32_t ticks(const fw_loop_t *l)
{
    return l->port->ticks ? l->port->ticks(l->port->ctx) : 0u;
}

static int64_t now_us(const fw_loop_t *l)
{
    return l->port->now_us(l->port->ctx);
}

static int send_all(const fw_loop_t *l, const bus_frame_t *frames, size_t n)
{
    for (size_t i = 0; i < n; ++i) {
        if (l->port->send(l->port->ctx, &frames[i]) != 0) {
            return -1;
        }
    }
    return 0;
}

/* One frame into the node, its cost metered. */
static void take(fw_loop_t *l, const bus_frame_t *f)
{
    const uint32_t t = ticks(l);
    fw_app_rx(l->app, f);
    l->cost_ticks += ticks(l) - t;
}

/* Frames until every device answered or the deadline passed, then what has
 * already arrived besides, up to FW_LOOP_DRAIN_MAX (a flood cannot stretch
 * the cycle). 0, or -1: the bus failed. */
static int collect(fw_loop_t *l, int64_t deadline_us)
{
    bus_frame_t f;
    int64_t until = deadline_us;
    for (unsigned drained = 0; drained <= FW_LOOP_DRAIN_MAX;) {
        if (fw_app_feedback_complete(l->app)) {
            until = now_us(l) - 1;
            ++drained;
        }
        const int r = l->port->recv(l->port->ctx, &f, until);
        if (r == FW_PORT_ERROR) {
            return -1;
        }
        if (r == FW_PORT_STOP) {
            l->stopping = 1;
            return 0;
        }
        if (r == 0) {
            return 0;
        }
        take(l, &f);
    }
    return 0;
}

/* Cycle 0 doubles as the boot handshake: SYNC(0) again until every device
 * answers, which a plant does with the same feedback, not stepping again. In
 * lockstep no sooner than the feedback wait: slow devices answer once. */
static int boot(fw_loop_t *l, const bus_frame_t *sync0)
{
    const int64_t give_up = now_us(l) + (int64_t)l->opts.boot_timeout_ms * 1000;
    const uint32_t repeat_ms = l->opts.realtime || l->opts.fb_timeout_ms < FW_BOOT_REPEAT_MS
                                   ? FW_BOOT_REPEAT_MS
                                   : l->opts.fb_timeout_ms;
    while (!l->stopping) {
        if (send_all(l, sync0, 1) != 0 || collect(l, now_us(l) + (int64_t)repeat_ms * 1000) != 0) {
            return FW_EXIT_IO;
        }
        if (fw_app_feedback_complete(l->app)) {
            return FW_EXIT_OK;
        }
        if (now_us(l) > give_up) {
            return FW_EXIT_NO_DEVICES;
        }
    }
    return FW_EXIT_OK;
}

/* A cycle's bus side after SYNC(k) is made: the boot in cycle 0, else SYNC
 * out and the feedback in. In real time 20 % of the period is left for the
 * computation and the command frames. */
static int exchange(fw_loop_t *l, const bus_frame_t *sync)
{
    if (l->k == 0) {
        return boot(l, sync);
    }
    if (send_all(l, sync, 1) != 0) {
        return FW_EXIT_IO;
    }
    const int64_t wait_us = l->opts.realtime ? (int32_t)(l->app->cfg.dt_s * R(0.8e6f))
                                             : (int64_t)l->opts.fb_timeout_ms * 1000;
    return collect(l, now_us(l) + wait_us) != 0 ? FW_EXIT_IO : FW_EXIT_OK;
}

/* One cycle, its frames out: FW_EXIT_OK, or the exit code that ends the run. */
static int cycle(fw_loop_t *l)
{
    bus_frame_t sync;
    bus_frame_t out[FW_APP_MAX_TX];
    l->cost_ticks = 0u;
    uint32_t t = ticks(l);
    fw_app_begin_cycle(l->app, &sync);
    l->cost_ticks += ticks(l) - t;
    const int rc = exchange(l, &sync);
    if (rc != FW_EXIT_OK) {
        return rc;
    }
    t = ticks(l);
    const size_t n = fw_app_end_cycle(l->app, out, FW_APP_MAX_TX);
    l->cost_ticks += ticks(l) - t;
    return send_all(l, out, n) != 0 ? FW_EXIT_IO : FW_EXIT_OK;
}

int fw_loop_run(fw_loop_t *l)
{
    while (l->opts.cycles < 0 || l->k < l->opts.cycles) {
        const int rc = cycle(l);
        if (rc != FW_EXIT_OK) {
            return rc;
        }
        const int go = l->port->idle(l->port->ctx, l);
        ++l->k;
        if (fw_app_silent_cycles(l->app) >= fw_loop_lost_after(l)) {
            return FW_EXIT_DEVICES_LOST;
        }
        if (go != FW_LOOP_GO || l->stopping) {
            return FW_EXIT_OK;
        }
    }
    return FW_EXIT_OK;
}
