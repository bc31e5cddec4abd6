/* biped-fw on an emulated Cortex-M4F (QEMU mps2-an386): the node of
 * main_linux.c, its frames on the board's UART as slink frames (a host
 * bridge puts them on vcan0), its command line and exit code through
 * semihosting. The cycle is fw_app's, the same object code as the host's
 * built for this CPU. */
#include <stdint.h>
#include <string.h>

#include "board.h"
#include "fw_app.h"
#include "fw_options.h"
#include "slink.h"

#define EXIT_USAGE 2
#define EXIT_NO_DEVICES 4
#define MAX_ARGS 64

typedef struct {
    long cycles;                /* < 0: run until the host stops the emulation */
    uint32_t fb_timeout_ms;
    uint32_t boot_timeout_ms;
    int autostart;
    int quiet;
    int profile;
    fw_config_t cfg;
    int key_set;
    uint8_t key[FW_KEY_LEN];
} options_t;

static const char k_usage[] =
    "usage: qemu-system-arm -M mps2-an386 -kernel biped-fw.elf -semihosting-config enable=on,arg=biped-fw,...\n"
    "The biped controller on an emulated Cortex-M4F: SYNC master of the 1 kHz lockstep cycle, its CAN FD\n"
    "frames on UART0 as slink frames (build/can-uart-bridge puts them on vcan0).\n\n"
    "  --cycles N            run N control cycles, 1..16000000, then exit (default: until the\n"
    "                        emulation stops)\n"
    "  --duration S          run S seconds of control time, 0.001..16000, then exit\n"
    "  --fb-timeout-ms N     how long to wait for a cycle's feedback, board time, 1..60000 (default 200)\n"
    "  --boot-timeout-s S    how long to wait for the devices' first answer (default 10)\n"
    "  --no-autostart        stay in STANDBY until FW_CMD says STAND\n"
    "  --quiet               no progress on the console\n"
    "  --profile             one line per cycle on the console, 'cost K TICKS': the system clock's ticks\n"
    "                        the node spent in cycle K (fw_app's work, not the link's framing)\n"
    "  --key FILE            FW_CMD's AES-128 key, 32 hex digits, read through semihosting (the host\n"
    "                        side checks the file's mode 0600); without it no FW_CMD is taken\n";

/* Whole numbers: within float's exact integers (2^24). */
static int parse_count(const char *text, real_t lo, real_t hi, real_t *out)
{
    return fw_options_number(text, lo, hi, out) && *out == (real_t)(int32_t)*out;
}

static void fail_usage(const char *a, const char *b)
{
    board_puts("biped-fw (m4): ");
    board_puts(a);
    board_puts(b);
    board_puts(" (see --help)\n");
}

/* The controller's options through fw_options (their one home, shared
 * with the host build), then the port's own. 0, or -1 after a message. */
static int parse_options(int argc, char **argv, options_t *o)
{
    *o = (options_t){ -1, 200u, 10000u, 1, 0, 0, { 0 }, 0, { 0 } };
    fw_config_default(&o->cfg);
    char err[160];
    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : 0;
        const int r = fw_options_apply(&o->cfg, a, v, err, sizeof(err));
        real_t x;
        if (r < 0) {
            fail_usage(err, "");
            return -1;
        }
        if (r == 1) {
            ++i;
        } else if (strcmp(a, "--help") == 0) {
            board_puts(k_usage);
            board_puts(fw_options_help);
            board_exit(0);
        } else if (strcmp(a, "--cycles") == 0 && parse_count(v, R(1.0f), R(16000000.0f), &x)) {
            o->cycles = (long)x;
            ++i;
        } else if (strcmp(a, "--duration") == 0 && fw_options_number(v, R(0.001f), R(16000.0f), &x)) {
            o->cycles = (long)(x * R(1000.0f) + R(0.5f));
            ++i;
        } else if (strcmp(a, "--fb-timeout-ms") == 0 && parse_count(v, R(1.0f), R(60000.0f), &x)) {
            o->fb_timeout_ms = (uint32_t)x;
            ++i;
        } else if (strcmp(a, "--boot-timeout-s") == 0 && fw_options_number(v, R(0.001f), R(3600.0f), &x)) {
            o->boot_timeout_ms = (uint32_t)(x * R(1000.0f));
            ++i;
        } else if (strcmp(a, "--no-autostart") == 0) {
            o->autostart = 0;
        } else if (strcmp(a, "--quiet") == 0) {
            o->quiet = 1;
        } else if (strcmp(a, "--profile") == 0) {
            o->profile = 1;
        } else if (strcmp(a, "--key") == 0 && v) {
            char text[2u * FW_KEY_LEN + 3u];
            const int n = board_read_file(v, (uint8_t *)text, sizeof(text));
            o->key_set = n > 0 && fw_options_key_hex(text, (size_t)n, o->key);
            memset(text, 0, sizeof(text));
            if (!o->key_set) {
                fail_usage("--key: cannot read a key (32 hex digits) from ", v);
                return -1;
            }
            ++i;
        } else {
            fail_usage("unknown option or bad value: ", a);
            return -1;
        }
    }
    if (fw_options_finish(&o->cfg, err, sizeof(err)) != 0) {
        fail_usage(err, "");
        return -1;
    }
    return 0;
}

static slink_decoder_t g_link;

/* The cycle's cost: the board's ticks inside fw_app only (begin, every frame,
 * end); waiting for bytes and the link's framing are the port's, which a CAN FD
 * controller would not spend. */
static uint32_t g_cost_ticks;

static void report_cost(long cycle, uint32_t ticks)
{
    char line[40] = "cost ";
    char digits[12];
    size_t n = 5u;
    const uint32_t fields[2] = { (uint32_t)cycle, ticks };
    for (int f = 0; f < 2; ++f) {
        size_t d = 0;
        uint32_t v = fields[f];
        do {
            digits[d++] = (char)('0' + v % 10u);
            v /= 10u;
        } while (v != 0u);
        while (d > 0u) {
            line[n++] = digits[--d];
        }
        line[n++] = f == 0 ? ' ' : '\n';
    }
    line[n] = '\0';
    board_puts(line);
}

static void send_frames(const fw_frame_t *frames, size_t n)
{
    uint8_t wire[SLINK_MAX_ENCODED];
    for (size_t i = 0; i < n; ++i) {
        const size_t len = slink_encode(&frames[i], wire, sizeof(wire));
        board_link_write(wire, len);
    }
}

/* Receives until every device answered or the board's clock passed the
 * deadline. */
static void collect_feedback(fw_app_t *app, uint32_t timeout_ms)
{
    const uint32_t t0 = board_ms();
    fw_frame_t f;
    while (!fw_app_feedback_complete(app) && board_ms() - t0 < timeout_ms) {
        const int c = board_link_getc();
        if (c >= 0 && slink_decode_byte(&g_link, (uint8_t)c, &f)) {
            const uint32_t t = board_ticks();
            fw_app_rx(app, &f);
            g_cost_ticks += board_ticks() - t;
        }
    }
}

/* Cycle 0 doubles as the boot handshake, as on the host: SYNC(0) repeated
 * every 100 ms until every device answers. 0, or 1 on the timeout. */
static int boot(fw_app_t *app, const options_t *o, const fw_frame_t *sync0)
{
    const uint32_t t0 = board_ms();
    while (board_ms() - t0 < o->boot_timeout_ms) {
        send_frames(sync0, 1);
        collect_feedback(app, 100u);
        if (fw_app_feedback_complete(app)) {
            return 0;
        }
    }
    return 1;
}

int main(void)
{
    static char cmdline[1024];
    char *argv[MAX_ARGS];
    const int argc = board_cmdline(cmdline, sizeof(cmdline), argv, MAX_ARGS);
    static options_t o;
    if (parse_options(argc, argv, &o) != 0) {
        return EXIT_USAGE;
    }
    board_init();
    slink_decoder_init(&g_link);
    o.cfg.autostart = o.autostart;
    static fw_app_t app;
    fw_app_init(&app, &o.cfg);
    if (o.key_set) {
        fw_app_set_key(&app, o.key);
        memset(o.key, 0, sizeof(o.key));
    }
    if (!o.quiet) {
        board_puts("biped-fw (m4): up, SYNC master on UART0\n");
    }
    fw_frame_t out[8];
    fw_frame_t sync;
    for (long k = 0; o.cycles < 0 || k < o.cycles; ++k) {
        g_cost_ticks = 0u;
        uint32_t t = board_ticks();
        fw_app_begin_cycle(&app, &sync);
        g_cost_ticks += board_ticks() - t;
        if (k == 0) {
            if (boot(&app, &o, &sync) != 0) {
                board_puts("biped-fw (m4): no device answered SYNC within the boot timeout; is the bridge "
                           "up and biped-sim running on its interface?\n");
                return EXIT_NO_DEVICES;
            }
        } else {
            send_frames(&sync, 1);
            collect_feedback(&app, o.fb_timeout_ms);
        }
        t = board_ticks();
        const size_t n = fw_app_end_cycle(&app, out, sizeof(out) / sizeof(out[0]));
        g_cost_ticks += board_ticks() - t;
        send_frames(out, n);
        if (o.profile) {
            report_cost(k, g_cost_ticks);
        }
        if (fw_app_silent_cycles(&app) >= 2u * app.cfg.watchdog_cycles) {
            board_puts("biped-fw (m4): every device went silent: SAFE latched, exiting; is biped-sim still "
                       "running?\n");
            return FW_EXIT_DEVICES_LOST;
        }
    }
    return 0;
}
