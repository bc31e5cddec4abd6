/* walk-cost: the controller node's cost per control cycle, for make bench.
 *
 * Replays the devices' frames of a recorded walk (a bus.log in candump -L
 * form) through fw_app, cycle by cycle, exactly as a port feeds it. Run
 * under valgrind --tool=callgrind it dumps the instruction count of each
 * cycle's fw_app_end_cycle (the whole control step: estimator, gait,
 * walking controller, ZMP, frame packing) as its own profile part; without
 * valgrind the requests are no-ops and it only replays.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <valgrind/callgrind.h>

#include "fw_app.h"
#include "fw_options.h"

static int hexval(int c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    return -1;
}

/* "(ts) iface ID##Fdata" or "ID#data"; returns 0 on a line it cannot read. */
static int parse_line(const char *line, bus_frame_t *f)
{
    const char *p = strchr(line, ')');
    if (!p) return 0;
    p = strchr(p + 2, ' ');
    if (!p) return 0;
    ++p;
    char *end = NULL;
    unsigned long id = strtoul(p, &end, 16);
    if (!end || *end != '#') return 0;
    p = end + 1;
    if (*p == '#') p += 2;   /* FD flags */
    memset(f, 0, sizeof(*f));
    f->id = (uint32_t)id;
    while (hexval(p[0]) >= 0 && hexval(p[1]) >= 0 && f->len < BUS_FRAME_MAX_LEN) {
        f->data[f->len++] = (uint8_t)(hexval(p[0]) * 16 + hexval(p[1]));
        p += 2;
    }
    return 1;
}

static int is_feedback(uint32_t id)
{
    return id == 0x181 || id == 0x182 || id == 0x191 || id == 0x192 || id == 0x1A0;
}

/* One control step, its instructions in a profile dump of their own. */
static void measured_end_cycle(fw_app_t *app)
{
    bus_frame_t out[FW_APP_MAX_TX];
    CALLGRIND_TOGGLE_COLLECT;
    (void)fw_app_end_cycle(app, out, FW_APP_MAX_TX);
    CALLGRIND_TOGGLE_COLLECT;
    CALLGRIND_DUMP_STATS;
}

int main(int argc, char **argv)
{
    if (argc < 2 || strcmp(argv[1], "--help") == 0) {
        fprintf(argc < 2 ? stderr : stdout,
                "usage: walk-cost BUS_LOG [controller options, e.g. --mode walk]\n"
                "Replays the device frames of a recorded session through the controller node; under\n"
                "valgrind --tool=callgrind each cycle's fw_app_end_cycle is its own dump.\n"
                "exit codes: 0 done, 1 cannot read BUS_LOG, 2 bad arguments\n");
        return argc < 2 ? 2 : 0;
    }
    fw_config_t cfg;
    char err[160] = "";
    fw_config_default(&cfg);
    for (int i = 2; i < argc;) {
        const int r = fw_options_apply(&cfg, argv[i], i + 1 < argc ? argv[i + 1] : NULL, err, sizeof(err));
        if (r <= 0) {
            fprintf(stderr, "walk-cost: %s\n", r < 0 ? err : "unknown controller option (see biped-fw --help)");
            return 2;
        }
        i += r;
    }
    if (fw_options_finish(&cfg, err, sizeof(err)) != 0) {
        fprintf(stderr, "walk-cost: %s\n", err);
        return 2;
    }
    FILE *log = fopen(argv[1], "r");
    if (!log) {
        perror(argv[1]);
        return 1;
    }
    static fw_app_t app;
    fw_app_init(&app, &cfg);
    char line[512];
    bus_frame_t f, sync;
    long cycles = 0;
    int open_cycle = 0;
    while (fgets(line, sizeof(line), log)) {
        if (!parse_line(line, &f)) continue;
        if (f.id == 0x080) {
            if (open_cycle) {
                measured_end_cycle(&app);
                ++cycles;
            }
            fw_app_begin_cycle(&app, &sync);
            open_cycle = 1;
        } else if (is_feedback(f.id)) {
            fw_app_rx(&app, &f);
        }
    }
    if (open_cycle) {
        measured_end_cycle(&app);
        ++cycles;
    }
    fclose(log);
    printf("{\"cycles\": %ld, \"final_state\": %d}\n", cycles, (int)app.state);
    return 0;
}
