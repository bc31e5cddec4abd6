/* fl_: the fault layer between the node and the plant. One implementation
 * behind both the gateway on the live bus (tools/hil/can_gateway.c,
 * vcan0 <-> vcan1) and the in-process runner, so that a fault file gives
 * the same faults, frame for frame, on either.
 *
 * Frames pass one at a time, each in a direction (to the plant or to the
 * node); every pass returns what leaves the layer, each output with its
 * own direction (a SYNC can release held frames towards the node). Time is
 * the cycle of the last SYNC that passed, read from its payload, so a
 * delay of n cycles is n SYNCs whatever the wall clock does.
 *
 * Decisions are seeded: each rule draws from its own generator, the same
 * number of draws for every frame it takes, so the faults of one rule do
 * not move when another rule is added. Cycle 0 (the boot handshake, which
 * a SocketCAN node repeats and an in-process one does not) is never
 * faulted. docs/faults.md has the spec language and the reactions. */
#ifndef BIPED_TOOLS_FAULT_LAYER_H
#define BIPED_TOOLS_FAULT_LAYER_H

#include <stddef.h>
#include <stdint.h>

#include "bus_frame.h"

#ifdef __cplusplus
extern "C" {
#endif

#define FL_MAX_RULES 16u
#define FL_MAX_IDS 12u
#define FL_MAX_HELD 256u
#define FL_MAX_FLOOD 200u       /* frames a flood rule injects per cycle, at most */
#define FL_MAX_DELAY 1000u      /* cycles a frame can be held, at most */
#define FL_SYNC_ID 0x080u

typedef enum { FL_TO_PLANT = 0, FL_TO_NODE = 1 } fl_dir_t;
typedef enum { FL_RULE_FRAMES = 0, FL_RULE_FLOOD = 1 } fl_kind_t;
typedef enum { FL_FLOOD_JUNK = 0, FL_FLOOD_REPLAY = 1 } fl_flood_t;

typedef struct {
    uint32_t matched, dropped, flipped, duplicated, delayed, reordered, injected;
} fl_counts_t;

typedef struct {
    fl_kind_t kind;
    uint32_t ids[FL_MAX_IDS];   /* frame rules: the IDs taken (any ID if n_ids is 0) */
    unsigned n_ids;
    uint32_t from_cycle, to_cycle;   /* active for from <= cycle < to */
    /* Probabilities per frame, 0..1. */
    double p_drop, p_flip, p_dup, p_delay, p_reorder;
    uint32_t delay_cycles;
    /* Flood rules: n frames per cycle towards the node, at each SYNC. */
    fl_flood_t flood;
    uint32_t flood_n;
    uint32_t flood_id;          /* junk: the rogue's ID; replay: the ID whose last frame is repeated */
    bus_frame_t last;            /* replay: the newest frame of flood_id towards the node */
    int have_last;
    uint64_t rng;
    fl_counts_t n;
} fl_rule_t;

/* When a held frame goes out: a delayed one at its release cycle's SYNC;
 * the others behind or ahead of the next frame of their direction, at the
 * next SYNC at the latest. */
enum {
    FL_AT_SYNC = 0,        /* delayed: at the SYNC of its release cycle */
    FL_AFTER_NEXT = 1,     /* reordered: behind the next frame of its direction */
    FL_BEFORE_NEXT = 2     /* a duplicate's copy: ahead of the next frame of its direction */
};

typedef struct {
    bus_frame_t frame;
    uint8_t dir;
    uint8_t on_next;            /* FL_AT_SYNC, or out just before or after the next frame of its direction */
    uint32_t release_cycle;     /* delay: out at the SYNC of this cycle */
} fl_held_t;

typedef struct {
    fl_rule_t rules[FL_MAX_RULES];
    unsigned n_rules;
    uint64_t seed;
    uint32_t cycle;             /* of the newest SYNC that passed */
    fl_held_t held[FL_MAX_HELD];
    unsigned n_held;
    uint32_t held_overflow;     /* frames dropped because the hold was full */
    /* Frames towards the plant dropped, flipped, delayed or reordered: the
     * most that the plant's record (bus.log) can lack or hold garbled. */
    uint32_t to_plant_faulted;
} fl_layer_t;

typedef struct {
    bus_frame_t frame;
    uint8_t dir;
} fl_out_t;

/* The most outputs one pass can give: every held frame, every flood's
 * frames, the frame itself. */
#define FL_MAX_OUT (FL_MAX_HELD + FL_MAX_RULES * FL_MAX_FLOOD + 1u)

void fl_init(fl_layer_t *fl, uint64_t seed);
/* Adds one rule from its text (docs/faults.md), e.g. "0x181+0x182:drop=0.01":
 * the first rule active in the cycle that names a frame's ID takes the frame.
 * 0 on success; -1 with a one-line reason in err. */
int fl_add_rule(fl_layer_t *fl, const char *spec, char *err, size_t err_len);
/* Passes one frame; writes what leaves the layer to out (at most cap) and
 * returns how many. Outputs beyond cap are dropped and counted as overflow. */
size_t fl_pass(fl_layer_t *fl, fl_dir_t dir, const bus_frame_t *in, fl_out_t *out, size_t cap);
/* The counters as JSON members (seed, held_overflow, held_at_end: frames
 * still held, never delivered; to_plant_faulted; rules: [...]), no braces. */
int fl_format_stats(const fl_layer_t *fl, char *buf, size_t len);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_TOOLS_FAULT_LAYER_H */
