/* The node's cycle loop, written once for every host: SYNC out, the
 * boot handshake, the feedback in until complete or timed out, the
 * cycle's end and its frames out, the watchdog's lost-plant exit.
 *
 * A host is a port (fw_port_t): the SocketCAN board (main_linux.c), the
 * MCU's UART link (main_m4.c) or the in-process runner's memory. The loop
 * only ever calls the port's four functions, so it never knows which.
 */
#ifndef BIPED_APP_FW_LOOP_H
#define BIPED_APP_FW_LOOP_H

#include <stdint.h>

#include "fw_app.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The exit codes the loop ends with, the same on every host. */
#define FW_EXIT_OK 0
#define FW_EXIT_IO 1            /* the port's bus failed */
#define FW_EXIT_USAGE 2         /* bad arguments (fw_options) */
#define FW_EXIT_NO_DEVICES 4    /* no device answered the boot's SYNC(0) */
/* FW_EXIT_DEVICES_LOST (5, fw_app.h): every device silent mid-run */

/* What fw_port_t.recv returns besides a frame (1) and the deadline (0). */
#define FW_PORT_ERROR (-1)      /* the bus failed */
#define FW_PORT_STOP (-2)       /* the host asks the loop to end after this cycle */

/* What fw_port_t.idle returns. */
#define FW_LOOP_GO 0
#define FW_LOOP_STOP 1          /* end after this cycle, exit code 0 */

struct fw_loop;

typedef struct {
    void *ctx;
    /* 0, or -1: the bus failed. */
    int (*send)(void *ctx, const bus_frame_t *f);
    /* One frame by deadline_us of now_us's clock: 1, 0 at the deadline,
     * or FW_PORT_ERROR / FW_PORT_STOP. A deadline already past polls. */
    int (*recv)(void *ctx, bus_frame_t *f, int64_t deadline_us);
    int64_t (*now_us)(void *ctx);
    /* After a cycle's frames are out (progress, pacing, traces):
     * FW_LOOP_GO or FW_LOOP_STOP. */
    int (*idle)(void *ctx, const struct fw_loop *loop);
    /* Optional: a free-running tick counter, to meter fw_app's own work. */
    uint32_t (*ticks)(void *ctx);
} fw_port_t;

/* How the loop runs, the node's loop options (fw_options.h). */
typedef struct {
    int64_t cycles;             /* cycles to run; < 0: until the port stops it */
    uint32_t fb_timeout_ms;     /* lockstep: how long a cycle waits for its feedback */
    uint32_t boot_timeout_ms;   /* how long SYNC(0) is repeated for the devices' first answer */
    int realtime;               /* the port paces SYNC by its clock (fw_loop.c: shorter waits) */
} fw_loop_opts_t;

typedef struct fw_loop {
    fw_app_t *app;
    const fw_port_t *port;
    fw_loop_opts_t opts;
    int64_t k;                  /* the next cycle to run */
    uint32_t cost_ticks;        /* port->ticks spent in fw_app during the last cycle */
    uint32_t lost_after;        /* real time: the silent cycles that end the run; else 0 (fw_loop_lost_after) */
    int stopping;               /* the port asked to stop: this cycle is the last */
} fw_loop_t;

void fw_loop_opts_default(fw_loop_opts_t *o);
/* The silent cycles that end the run (FW_EXIT_DEVICES_LOST): twice the
 * watchdog's in force in lockstep, one second's in real time. */
uint32_t fw_loop_lost_after(const fw_loop_t *loop);
void fw_loop_init(fw_loop_t *loop, fw_app_t *app, const fw_port_t *port, const fw_loop_opts_t *opts);
/* Cycles from loop->k until opts.cycles, the port's stop or a reason to
 * end: the exit code. It may be called again to go on from loop->k. */
int fw_loop_run(fw_loop_t *loop);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_APP_FW_LOOP_H */
