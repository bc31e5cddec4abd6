/* biped-gateway: the fault layer on the live bus. The node sits on one
 * CAN FD interface, the plant on another, and every frame between them
 * passes the gateway, which forwards it through fault_layer.c: the very
 * rules, seeds and decisions of the in-process runner's --fault.
 *
 * It runs until SIGINT or SIGTERM (the session stops it after the plant
 * has finished), then writes its counters. */
#define _GNU_SOURCE
#include <errno.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "can_link.h"
#include "host_main.h"
#include "fault_layer.h"

static void usage(FILE *out)
{
    fprintf(out,
            "usage: biped-gateway [--node-iface NAME] [--plant-iface NAME] [--fault RULE ...] [options]\n"
            "Forwards every frame between the node's and the plant's CAN FD interfaces through the\n"
            "fault layer (docs/faults.md), until SIGINT or SIGTERM.\n\n"
            "  --node-iface NAME   the node's interface (default vcan0)\n"
            "  --plant-iface NAME  the plant's interface (default vcan1)\n"
            "  --fault RULE        a fault rule, repeatable: IDS:key=value,... (drop, flip, dup, delay,\n"
            "                      delay_cycles, reorder, from, to) or flood:n=N,kind=junk|replay,id=ID\n"
            "  --fault-seed N      the faults' seed (default 1)\n"
            "  --stats FILE        the fault counters as JSON at exit\n"
            "  --quiet             nothing on stderr but errors\n"
            "  --help              this text\n\n"
            "exit codes: 0 stopped by a signal, 1 bus I/O error, 2 bad arguments,\n"
            "            3 an interface is missing or not CAN FD\n");
}

typedef struct {
    const char *node_iface, *plant_iface, *stats_path;
    int quiet;
} options_t;

static int parse_seed(const char *v, uint64_t *seed)
{
    char *end = NULL;
    errno = 0;
    const unsigned long long s = strtoull(v, &end, 10);
    if (v[0] == '-' || end == v || *end != '\0' || errno != 0) {
        return -1;
    }
    *seed = s;
    return 0;
}

/* Options into o, rules into fl (the seed first, so rules get theirs). */
static int parse_options(int argc, char **argv, options_t *o, fl_layer_t *fl)
{
    *o = (options_t){ "vcan0", "vcan1", NULL, 0 };
    uint64_t seed = 1;
    for (int i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--fault-seed") == 0 && i + 1 < argc && parse_seed(argv[i + 1], &seed) != 0) {
            fprintf(stderr, "biped-gateway: --fault-seed needs an integer >= 0, got '%s'\n", argv[i + 1]);
            return -1;
        }
    }
    fl_init(fl, seed);
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        char err[200];
        if (strcmp(a, "--help") == 0) {
            usage(stdout);
            exit(0);
        } else if (strcmp(a, "--quiet") == 0) {
            o->quiet = 1;
        } else if (!v) {
            fprintf(stderr, "biped-gateway: unknown or incomplete option '%s' (see --help)\n", a);
            return -1;
        } else if (strcmp(a, "--node-iface") == 0) {
            o->node_iface = argv[++i];
        } else if (strcmp(a, "--plant-iface") == 0) {
            o->plant_iface = argv[++i];
        } else if (strcmp(a, "--stats") == 0) {
            o->stats_path = argv[++i];
        } else if (strcmp(a, "--fault-seed") == 0) {
            ++i;
        } else if (strcmp(a, "--fault") == 0) {
            if (fl_add_rule(fl, v, err, sizeof(err)) != 0) {
                fprintf(stderr, "biped-gateway: --fault: %s\n", err);
                return -1;
            }
            ++i;
        } else {
            fprintf(stderr, "biped-gateway: unknown option '%s' (see --help)\n", a);
            return -1;
        }
    }
    if (strcmp(o->node_iface, o->plant_iface) == 0) {
        fprintf(stderr, "biped-gateway: the node and the plant need two interfaces, got '%s' twice\n",
                o->node_iface);
        return -1;
    }
    return 0;
}

static int open_link(can_link_t *link, const char *iface)
{
    char err[256];
    if (can_link_open(link, iface, err, sizeof(err)) != CAN_LINK_OK) {
        fprintf(stderr, "biped-gateway: %s; fix: 'IFACE=%s make vcan', or run it in the VM "
                        "('.venv/bin/biped-hil run --transport socketcan --faults FILE')\n", err, iface);
        return -1;
    }
    return 0;
}

/* One frame in from `dir`'s source side, its outputs onto their sides. */
static int forward(fl_layer_t *fl, fl_dir_t dir, const bus_frame_t *f, can_link_t links[2])
{
    static fl_out_t out[FL_MAX_OUT];
    const size_t n = fl_pass(fl, dir, f, out, FL_MAX_OUT);
    for (size_t i = 0; i < n; ++i) {
        /* links[FL_TO_PLANT] is the plant's side. */
        if (can_link_send(&links[out[i].dir], &out[i].frame) != 0) {
            return -1;
        }
    }
    return 0;
}

static int run(fl_layer_t *fl, can_link_t links[2], unsigned long *frames)
{
    /* links[0] the plant's side, links[1] the node's: a frame read on the
     * node's side goes towards the plant, and the other way round. */
    struct pollfd fds[2] = { { links[FL_TO_NODE].fd, POLLIN, 0 }, { links[FL_TO_PLANT].fd, POLLIN, 0 } };
    while (!host_stop_requested()) {
        if (poll(fds, 2, 200) < 0) {
            if (errno == EINTR) {
                continue;
            }
            return -1;
        }
        for (int side = 0; side < 2; ++side) {
            if (!(fds[side].revents & POLLIN)) {
                continue;
            }
            const fl_dir_t dir = side == 0 ? FL_TO_PLANT : FL_TO_NODE;
            can_link_t *from = &links[side == 0 ? FL_TO_NODE : FL_TO_PLANT];
            bus_frame_t f;
            const int r = can_link_recv(from, &f, can_link_now_ns());
            if (r < 0) {
                return -1;
            }
            if (r == 1) {
                ++*frames;
                if (forward(fl, dir, &f, links) != 0) {
                    return -1;
                }
            }
        }
    }
    return 0;
}

static void write_stats(const char *path, const fl_layer_t *fl)
{
    static char members[8192];
    if (!path || fl_format_stats(fl, members, sizeof(members)) != 0) {
        return;
    }
    FILE *f = fopen(path, "w");
    if (!f) {
        fprintf(stderr, "biped-gateway: cannot write '%s': %s\n", path, strerror(errno));
        return;
    }
    fprintf(f, "{%s}\n", members);
    fclose(f);
}

int main(int argc, char **argv)
{
    static fl_layer_t fl;
    options_t o;
    if (parse_options(argc, argv, &o, &fl) != 0) {
        return HOST_EXIT_USAGE;
    }
    host_stop_install();
    can_link_t links[2];
    if (open_link(&links[FL_TO_PLANT], o.plant_iface) != 0) {
        return HOST_EXIT_NO_CAN;
    }
    if (open_link(&links[FL_TO_NODE], o.node_iface) != 0) {
        can_link_close(&links[FL_TO_PLANT]);
        return HOST_EXIT_NO_CAN;
    }
    /* Always said: the session waits for it before it starts the plant. */
    {
        fprintf(stderr, "biped-gateway: ready, %s <-> %s, %u rules\n", o.node_iface, o.plant_iface, fl.n_rules);
    }
    unsigned long frames = 0;
    const int rc = run(&fl, links, &frames);
    if (rc != 0) {
        fprintf(stderr, "biped-gateway: bus I/O error: %s\n", strerror(errno));
    }
    write_stats(o.stats_path, &fl);
    if (!o.quiet) {
        fprintf(stderr, "biped-gateway: %lu frames in, %u held-overflow\n", frames, fl.held_overflow);
    }
    can_link_close(&links[0]);
    can_link_close(&links[1]);
    return rc == 0 ? 0 : HOST_EXIT_IO;
}
