/* The fault layer (fault_layer.h). */
#include "fault_layer.h"

#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- seeded draws ---------------------------------------------------- */

/* splitmix64: spreads the session's seed and a rule's index into a
 * generator state that is never zero. */
static uint64_t mix_seed(uint64_t x)
{
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    x ^= x >> 31;
    return x ? x : 1u;
}

/* xorshift64*: small, fast, and the same sequence on every host. */
static uint64_t next_u64(uint64_t *s)
{
    uint64_t x = *s;
    x ^= x >> 12;
    x ^= x << 25;
    x ^= x >> 27;
    *s = x;
    return x * 0x2545F4914F6CDD1Dull;
}

static double next_unit(uint64_t *s)
{
    return (double)(next_u64(s) >> 11) * (1.0 / 9007199254740992.0);
}

/* ---- rule text ----------------------------------------------------------- */

static int fail(char *err, size_t len, const char *fmt, ...)
{
    if (err && len) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err, len, fmt, ap);
        va_end(ap);
    }
    return -1;
}

static int parse_u32(const char *s, size_t n, uint32_t max, uint32_t *out)
{
    char buf[24];
    if (n == 0 || n >= sizeof(buf) || s[0] == '-' || s[0] == '+') {
        return -1;
    }
    memcpy(buf, s, n);
    buf[n] = '\0';
    char *end = NULL;
    errno = 0;
    const unsigned long long v = strtoull(buf, &end, 0);
    if (errno != 0 || *end != '\0' || v > max) {
        return -1;
    }
    *out = (uint32_t)v;
    return 0;
}

static int parse_prob(const char *s, size_t n, double *out)
{
    char buf[32];
    if (n == 0 || n >= sizeof(buf)) {
        return -1;
    }
    memcpy(buf, s, n);
    buf[n] = '\0';
    char *end = NULL;
    errno = 0;
    const double v = strtod(buf, &end);
    if (errno != 0 || *end != '\0' || !(v >= 0.0 && v <= 1.0)) {
        return -1;
    }
    *out = v;
    return 0;
}

/* "0x181+0x182" or "*": the IDs a frame rule takes. */
static int parse_ids(fl_rule_t *r, const char *s, size_t n, char *err, size_t err_len)
{
    if (n == 1 && s[0] == '*') {
        r->n_ids = 0;
        return 0;
    }
    size_t pos = 0;
    while (pos < n) {
        const char *plus = memchr(s + pos, '+', n - pos);
        const size_t end = plus ? (size_t)(plus - s) : n;
        uint32_t id = 0;
        if (r->n_ids >= FL_MAX_IDS) {
            return fail(err, err_len, "a rule takes at most %u IDs", FL_MAX_IDS);
        }
        if (parse_u32(s + pos, end - pos, 0x7FFu, &id) != 0) {
            return fail(err, err_len, "'%.*s' is no 11-bit CAN ID (0x000..0x7FF, or * for any)",
                        (int)(end - pos), s + pos);
        }
        r->ids[r->n_ids++] = id;
        pos = end + 1;
        if (plus && pos == n) {
            return fail(err, err_len, "an ID list ends in '+'");
        }
    }
    return r->n_ids ? 0 : fail(err, err_len, "a rule needs an ID, an ID list or *");
}

static int set_key(fl_rule_t *r, const char *k, size_t kn, const char *v, size_t vn, char *err, size_t err_len)
{
#define KEY(name) (kn == sizeof(name) - 1 && memcmp(k, name, kn) == 0)
    int bad = 0;
    if (KEY("from")) {
        bad = parse_u32(v, vn, UINT32_MAX - 1u, &r->from_cycle);
    } else if (KEY("to")) {
        bad = parse_u32(v, vn, UINT32_MAX, &r->to_cycle);
    } else if (r->kind == FL_RULE_FLOOD && KEY("n")) {
        bad = parse_u32(v, vn, FL_MAX_FLOOD, &r->flood_n) || r->flood_n == 0;
    } else if (r->kind == FL_RULE_FLOOD && KEY("id")) {
        bad = parse_u32(v, vn, 0x7FFu, &r->flood_id);
    } else if (r->kind == FL_RULE_FLOOD && KEY("kind")) {
        if (vn == 4 && memcmp(v, "junk", 4) == 0) {
            r->flood = FL_FLOOD_JUNK;
        } else if (vn == 6 && memcmp(v, "replay", 6) == 0) {
            r->flood = FL_FLOOD_REPLAY;
        } else {
            bad = 1;
        }
    } else if (r->kind == FL_RULE_FRAMES && KEY("drop")) {
        bad = parse_prob(v, vn, &r->p_drop);
    } else if (r->kind == FL_RULE_FRAMES && KEY("flip")) {
        bad = parse_prob(v, vn, &r->p_flip);
    } else if (r->kind == FL_RULE_FRAMES && KEY("dup")) {
        bad = parse_prob(v, vn, &r->p_dup);
    } else if (r->kind == FL_RULE_FRAMES && KEY("delay")) {
        bad = parse_prob(v, vn, &r->p_delay);
    } else if (r->kind == FL_RULE_FRAMES && KEY("delay_cycles")) {
        bad = parse_u32(v, vn, FL_MAX_DELAY, &r->delay_cycles) || r->delay_cycles == 0;
    } else if (r->kind == FL_RULE_FRAMES && KEY("reorder")) {
        bad = parse_prob(v, vn, &r->p_reorder);
    } else {
        return fail(err, err_len, "unknown key '%.*s' in a %s rule (see docs/faults.md)", (int)kn, k,
                    r->kind == FL_RULE_FLOOD ? "flood" : "frame");
    }
#undef KEY
    if (bad) {
        return fail(err, err_len, "bad value '%.*s' for '%.*s' (probabilities 0..1, cycles >= 0, "
                    "delay_cycles 1..%u, flood n 1..%u, IDs 0x000..0x7FF)", (int)vn, v, (int)kn, k,
                    FL_MAX_DELAY, FL_MAX_FLOOD);
    }
    return 0;
}

/* Whether "key=value,..." sets `key`. */
static int has_key(const char *s, const char *key)
{
    const size_t n = strlen(key);
    for (const char *p = s; p && *p; p = strchr(p, ',') ? strchr(p, ',') + 1 : NULL) {
        if (strncmp(p, key, n) == 0 && p[n] == '=') {
            return 1;
        }
    }
    return 0;
}

/* SYNC by name: "*" does not take it (names_sync is 0 for an any-ID rule,
 * and rule_for keeps SYNC from such a rule). */
static int names_sync(const fl_rule_t *r)
{
    for (unsigned i = 0; i < r->n_ids; ++i) {
        if (r->ids[i] == FL_SYNC_ID) {
            return 1;
        }
    }
    return 0;
}

/* "key=value,key=value" */
static int parse_keys(fl_rule_t *r, const char *s, char *err, size_t err_len)
{
    while (*s) {
        const char *comma = strchr(s, ',');
        const size_t n = comma ? (size_t)(comma - s) : strlen(s);
        const char *eq = memchr(s, '=', n);
        if (!eq || eq == s) {
            return fail(err, err_len, "'%.*s' is no key=value", (int)n, s);
        }
        if (set_key(r, s, (size_t)(eq - s), eq + 1, n - (size_t)(eq - s) - 1u, err, err_len) != 0) {
            return -1;
        }
        s += n;
        if (comma) {
            ++s;
            if (!*s) {
                return fail(err, err_len, "a rule ends in ','");
            }
        }
    }
    return 0;
}

void fl_init(fl_layer_t *fl, uint64_t seed)
{
    memset(fl, 0, sizeof(*fl));
    fl->seed = seed;
}

int fl_add_rule(fl_layer_t *fl, const char *spec, char *err, size_t err_len)
{
    if (!spec) {
        return fail(err, err_len, "no rule");
    }
    if (fl->n_rules >= FL_MAX_RULES) {
        return fail(err, err_len, "at most %u fault rules", FL_MAX_RULES);
    }
    const char *colon = strchr(spec, ':');
    if (!colon || !colon[1]) {
        return fail(err, err_len, "'%s' is no rule: TARGET:key=value,... (docs/faults.md)", spec);
    }
    fl_rule_t r;
    memset(&r, 0, sizeof(r));
    r.to_cycle = UINT32_MAX;
    r.delay_cycles = 1;
    const size_t tn = (size_t)(colon - spec);
    if (tn == 5 && memcmp(spec, "flood", 5) == 0) {
        r.kind = FL_RULE_FLOOD;
    } else if (parse_ids(&r, spec, tn, err, err_len) != 0) {
        return -1;
    }
    if (parse_keys(&r, colon + 1, err, err_len) != 0) {
        return -1;
    }
    if (r.to_cycle <= r.from_cycle) {
        return fail(err, err_len, "'%s': 'to' must be after 'from'", spec);
    }
    if (r.kind == FL_RULE_FLOOD && r.flood_n == 0) {
        return fail(err, err_len, "'%s': a flood needs n=FRAMES_PER_CYCLE", spec);
    }
    if (r.kind == FL_RULE_FLOOD && r.flood == FL_FLOOD_REPLAY && !has_key(colon + 1, "id")) {
        return fail(err, err_len, "'%s': a replay flood needs id=ID, the frame it repeats", spec);
    }
    if (r.kind == FL_RULE_FRAMES && names_sync(&r) && (r.p_dup > 0.0 || r.p_delay > 0.0 || r.p_reorder > 0.0)) {
        /* A second, late or moved SYNC makes the plant answer where the
         * node is still sending: its order would be the sockets', not the
         * lockstep's. SYNC may be lost or corrupted only. */
        return fail(err, err_len, "'%s': SYNC (0x080) can be dropped or flipped, not duplicated, delayed or "
                    "reordered", spec);
    }
    r.rng = mix_seed(fl->seed ^ mix_seed(fl->n_rules + 1u));
    fl->rules[fl->n_rules++] = r;
    return 0;
}

/* ---- the pass ------------------------------------------------------------ */

typedef struct {
    fl_out_t *out;
    size_t cap, n;
    fl_layer_t *fl;
} sink_t;

static void emit(sink_t *s, fl_dir_t dir, const bus_frame_t *f)
{
    if (s->n >= s->cap) {
        ++s->fl->held_overflow;
        return;
    }
    s->out[s->n].frame = *f;
    s->out[s->n].dir = (uint8_t)dir;
    ++s->n;
}

static void hold(fl_layer_t *fl, fl_dir_t dir, const bus_frame_t *f, int on_next, uint32_t release_cycle)
{
    if (fl->n_held >= FL_MAX_HELD) {
        ++fl->held_overflow;
        return;
    }
    fl_held_t *h = &fl->held[fl->n_held++];
    h->frame = *f;
    h->dir = (uint8_t)dir;
    h->on_next = (uint8_t)on_next;
    h->release_cycle = release_cycle;
}

/* Emits in held order the due frames among the first n (on_next: those of `dir`
 * waiting for that kind of next frame; FL_AT_SYNC: all due by `cycle` and all
 * waiting for a next frame), keeping the rest in order. */
static void release(fl_layer_t *fl, sink_t *s, unsigned n, int on_next, fl_dir_t dir, uint32_t cycle)
{
    unsigned keep = 0;
    for (unsigned i = 0; i < fl->n_held; ++i) {
        const fl_held_t *h = &fl->held[i];
        int due = 0;
        if (i < n) {
            due = on_next != FL_AT_SYNC ? (h->on_next == on_next && h->dir == dir)
                                        : (h->on_next != FL_AT_SYNC || h->release_cycle <= cycle);
        }
        if (due) {
            emit(s, (fl_dir_t)h->dir, &h->frame);
        } else {
            fl->held[keep++] = *h;
        }
    }
    fl->n_held = keep;
}

static int active(const fl_rule_t *r, uint32_t cycle)
{
    return cycle > 0u && cycle >= r->from_cycle && cycle < r->to_cycle;
}

static void flood(fl_rule_t *r, sink_t *s)
{
    for (uint32_t i = 0; i < r->flood_n; ++i) {
        bus_frame_t f;
        if (r->flood == FL_FLOOD_REPLAY) {
            if (!r->have_last) {
                return;
            }
            f = r->last;
        } else {
            memset(&f, 0, sizeof(f));
            f.id = r->flood_id;
            f.len = 8;
            const uint64_t bits = next_u64(&r->rng);
            memcpy(f.data, &bits, sizeof(bits));
        }
        ++r->n.injected;
        emit(s, FL_TO_NODE, &f);
    }
}

/* A new SYNC: frames held for this cycle go out (and every reorder-held
 * one, which waited for a frame that did not come), then the floods. */
static void on_new_cycle(fl_layer_t *fl, sink_t *s, uint32_t cycle)
{
    fl->cycle = cycle;
    release(fl, s, fl->n_held, FL_AT_SYNC, FL_TO_PLANT, cycle);
    for (unsigned i = 0; i < fl->n_rules; ++i) {
        fl_rule_t *r = &fl->rules[i];
        if (r->kind == FL_RULE_FLOOD && active(r, cycle)) {
            flood(r, s);
        }
    }
}

/* The first frame rule that names the ID and is active this cycle; an
 * any-ID rule takes every frame but SYNC. */
static fl_rule_t *rule_for(fl_layer_t *fl, uint32_t id)
{
    for (unsigned i = 0; i < fl->n_rules; ++i) {
        fl_rule_t *r = &fl->rules[i];
        if (r->kind != FL_RULE_FRAMES || !active(r, fl->cycle)) {
            continue;
        }
        if (r->n_ids == 0 && id != FL_SYNC_ID) {
            return r;
        }
        for (unsigned j = 0; j < r->n_ids; ++j) {
            if (r->ids[j] == id) {
                return r;
            }
        }
    }
    return NULL;
}

static void remember_for_replay(fl_layer_t *fl, fl_dir_t dir, const bus_frame_t *f)
{
    for (unsigned i = 0; dir == FL_TO_NODE && i < fl->n_rules; ++i) {
        fl_rule_t *r = &fl->rules[i];
        if (r->kind == FL_RULE_FLOOD && r->flood == FL_FLOOD_REPLAY && r->flood_id == f->id) {
            r->last = *f;
            r->have_last = 1;
        }
    }
}

/* One frame through its rule: every draw is made whatever the outcome,
 * so the sequence of one fault does not depend on the others. */
static void apply_rule(fl_layer_t *fl, fl_rule_t *r, sink_t *s, fl_dir_t dir, bus_frame_t f)
{
    const int drop = next_unit(&r->rng) < r->p_drop;
    const int flip = next_unit(&r->rng) < r->p_flip;
    const uint64_t bit = next_u64(&r->rng);
    const int dup = next_unit(&r->rng) < r->p_dup;
    const int delay = next_unit(&r->rng) < r->p_delay;
    const int reorder = next_unit(&r->rng) < r->p_reorder;
    ++r->n.matched;
    if (dir == FL_TO_PLANT && (drop || flip || delay || reorder)) {
        ++fl->to_plant_faulted;
    }
    if (drop) {
        ++r->n.dropped;
        return;
    }
    if (flip && f.len > 0) {
        const unsigned pos = (unsigned)(bit % (8u * f.len));
        f.data[pos / 8u] ^= (uint8_t)(1u << (pos % 8u));
        ++r->n.flipped;
    }
    if (delay) {
        ++r->n.delayed;
        hold(fl, dir, &f, FL_AT_SYNC, fl->cycle + r->delay_cycles);
        return;
    }
    if (reorder) {
        ++r->n.reordered;
        hold(fl, dir, &f, FL_AFTER_NEXT, 0);
        return;
    }
    emit(s, dir, &f);
    /* The copy goes just ahead of the next frame of its direction (or at the
     * next SYNC), never last: behind the frame that completes the node's cycle
     * it would race the cycle's end over SocketCAN and count in either cycle. */
    if (dup) {
        ++r->n.duplicated;
        hold(fl, dir, &f, FL_BEFORE_NEXT, 0);
    }
}

size_t fl_pass(fl_layer_t *fl, fl_dir_t dir, const bus_frame_t *in, fl_out_t *out, size_t cap)
{
    sink_t s = { out, cap, 0, fl };
    if (dir == FL_TO_PLANT && in->id == FL_SYNC_ID && in->len >= 5u) {
        const uint32_t cycle = (uint32_t)in->data[1] | (uint32_t)in->data[2] << 8 |
                               (uint32_t)in->data[3] << 16 | (uint32_t)in->data[4] << 24;
        if (cycle > fl->cycle) {
            on_new_cycle(fl, &s, cycle);
        }
    }
    /* Copies held before this frame go out ahead of it, frames held for
     * reordering behind it, whatever happens to it; what this frame's own
     * rule holds waits for the next. */
    release(fl, &s, fl->n_held, FL_BEFORE_NEXT, dir, 0);
    const unsigned held_before = fl->n_held;
    fl_rule_t *r = rule_for(fl, in->id);
    if (r) {
        apply_rule(fl, r, &s, dir, *in);
    } else {
        emit(&s, dir, in);
    }
    release(fl, &s, held_before, FL_AFTER_NEXT, dir, 0);
    remember_for_replay(fl, dir, in);
    return s.n;
}

int fl_format_stats(const fl_layer_t *fl, char *buf, size_t len)
{
    size_t used = 0;
    int w = snprintf(buf, len,
                     "\"seed\": %llu, \"held_overflow\": %u, \"held_at_end\": %u, \"to_plant_faulted\": %u, "
                     "\"rules\": [", (unsigned long long)fl->seed, fl->held_overflow, fl->n_held, fl->to_plant_faulted);
    for (unsigned i = 0; w >= 0 && (size_t)w < len - used && i < fl->n_rules; ++i) {
        used += (size_t)w;
        const fl_counts_t *c = &fl->rules[i].n;
        w = snprintf(buf + used, len - used,
                     "%s{\"kind\": \"%s\", \"matched\": %u, \"dropped\": %u, \"flipped\": %u, "
                     "\"duplicated\": %u, \"delayed\": %u, \"reordered\": %u, \"injected\": %u}",
                     i ? ", " : "", fl->rules[i].kind == FL_RULE_FLOOD ? "flood" : "frames", c->matched,
                     c->dropped, c->flipped, c->duplicated, c->delayed, c->reordered, c->injected);
    }
    if (w < 0 || (size_t)w >= len - used) {
        return -1;
    }
    used += (size_t)w;
    w = snprintf(buf + used, len - used, "]");
    return (w < 0 || (size_t)w >= len - used) ? -1 : 0;
}
