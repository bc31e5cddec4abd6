/* biped-fw on an emulated Cortex-M4F (QEMU mps2-an386): a port of fw_loop,
 * the node of main_linux.c, its frames on the board's UART as slink frames
 * (a host bridge puts them on vcan0), its command line and exit code
 * through semihosting; the same object code as the host's, for this CPU. */
#include <stdint.h>
#include <string.h>

#include "board.h"
#include "fw_loop.h"
#include "fw_options.h"
#include "slink.h"

#define MAX_ARGS 64

typedef struct {
    slink_decoder_t link;
    int profile;                /* --profile: one line per cycle, its cost */
} m4_port_t;

static const char k_usage[] =
    "usage: qemu-system-arm -M mps2-an386 -kernel biped-fw.elf -semihosting-config enable=on,arg=biped-fw,...\n"
    "The biped node on a Cortex-M4F, its frames on UART0 as slink frames (build/can-uart-bridge).\n"
    "  --profile    'cost K TICKS' per cycle: the ticks fw_app spent in cycle K\n"
    "The other options are the Linux node's, by the same parser: build/biped-fw --help lists them.\n";

static int port_option(void *ctx, const char *name, const char *value, char *err, size_t err_len)
{
    (void)value;
    (void)err;
    (void)err_len;
    if (strcmp(name, "--profile") != 0) {
        return 0;
    }
    ((m4_port_t *)ctx)->profile = 1;
    return 1;
}

/* "cost K TICKS" on the console, without printf. */
static void report_cost(uint32_t cycle, uint32_t ticks)
{
    char line[40] = "cost ";
    char digits[12];
    size_t n = 5u;
    const uint32_t fields[2] = { cycle, ticks };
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

static int port_send(void *ctx, const bus_frame_t *f)
{
    (void)ctx;
    uint8_t wire[SLINK_MAX_ENCODED];
    board_link_write(wire, slink_encode(f, wire, sizeof(wire)));
    return 0;
}

static int64_t port_now_us(void *ctx)
{
    (void)ctx;
    return (int64_t)board_ms() * 1000;
}

/* The link's bytes until a whole frame or the deadline (the board's clock;
 * a deadline past still takes the bytes already waiting). */
static int port_recv(void *ctx, bus_frame_t *f, int64_t deadline_us)
{
    m4_port_t *p = ctx;
    for (;;) {
        const int c = board_link_getc();
        if (c >= 0 && slink_decode_byte(&p->link, (uint8_t)c, f)) {
            return 1;
        }
        if (c < 0 && port_now_us(ctx) >= deadline_us) {
            return 0;
        }
    }
}

static int port_idle(void *ctx, const fw_loop_t *loop)
{
    if (((m4_port_t *)ctx)->profile) {
        report_cost((uint32_t)loop->k, loop->cost_ticks);
    }
    return FW_LOOP_GO;
}

static uint32_t port_ticks(void *ctx)
{
    (void)ctx;
    return board_ticks();
}

/* The options and the key: 0, or -1 after a message. */
static int set_up(int argc, char **argv, m4_port_t *p, fw_node_options_t *o, uint8_t key[FW_KEY_LEN])
{
    char err[160];
    const int r = fw_options_parse(o, argc, argv, port_option, p, err, sizeof(err));
    if (r == 1) {
        board_puts(k_usage);
        board_exit(0);
    }
    if (r == 0 && o->list_params) {
        board_puts("biped-fw (m4): --list-params is the host's: build/biped-fw --list-params prints the same "
                   "tables\n");
        return -1;
    }
    if (r != 0) {
        board_puts("biped-fw (m4): ");
        board_puts(err);
        board_puts("\n");
        return -1;
    }
    char text[2u * FW_KEY_LEN + 3u];
    const int n = o->key_path ? board_read_file(o->key_path, (uint8_t *)text, sizeof(text)) : 0;
    const int ok = !o->key_path || (n > 0 && fw_options_key_hex(text, (size_t)n, key));
    memset(text, 0, sizeof(text));
    if (!ok) {
        board_puts("biped-fw (m4): --key: cannot read a key (32 hex digits) from ");
        board_puts(o->key_path);
        board_puts(" (see --help)\n");
    }
    return ok ? 0 : -1;
}

int main(void)
{
    static char cmdline[1024];
    char *argv[MAX_ARGS];
    const int argc = board_cmdline(cmdline, sizeof(cmdline), argv, MAX_ARGS);
    static m4_port_t p;
    static fw_node_options_t o;
    static fw_app_t app;
    uint8_t key[FW_KEY_LEN];
    if (set_up(argc, argv, &p, &o, key) != 0) {
        return FW_EXIT_USAGE;
    }
    if (o.check) {
        return FW_EXIT_OK;
    }
    board_init();
    slink_decoder_init(&p.link);
    fw_app_init(&app, &o.cfg);
    if (o.key_path) {
        fw_app_set_key(&app, key);
        memset(key, 0, sizeof(key));
    }
    if (!o.quiet) {
        board_puts("biped-fw (m4): up, SYNC master on UART0\n");
    }
    const fw_port_t port = { &p, port_send, port_recv, port_now_us, port_idle, port_ticks };
    static fw_loop_t loop;
    fw_loop_init(&loop, &app, &port, &o.loop);
    const int rc = fw_loop_run(&loop);
    if (rc == FW_EXIT_NO_DEVICES) {
        board_puts("biped-fw (m4): no device answered SYNC within the boot timeout; is the bridge up and "
                   "biped-sim running on its interface?\n");
    } else if (rc == FW_EXIT_DEVICES_LOST) {
        board_puts("biped-fw (m4): every device went silent: SAFE latched, exiting; is biped-sim still "
                   "running?\n");
    }
    return rc;
}
