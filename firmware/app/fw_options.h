/* The node's command-line options, parsed once for every host: the
 * controller's (biped-fw on SocketCAN and on the MCU, biped-inproc) and
 * the loop's (a node on a bus). */
#ifndef BIPED_APP_FW_OPTIONS_H
#define BIPED_APP_FW_OPTIONS_H

#include <stddef.h>

#include "fw_app.h"
#include "fw_loop.h"

#ifdef __cplusplus
extern "C" {
#endif

/* --set NAME=VALUE, the named options that set one row each (--comp on,
 * --steps 12) and --no-autostart: the arguments taken (2, or 1 for a flag),
 * 0 for none of them, or -1 with a message naming the row and range in err. */
int fw_options_apply(fw_config_t *cfg, const char *name, const char *value, char *err, size_t err_len);

/* The controller options' help lines, their defaults from `defaults`. */
typedef void (*fw_put_fn)(void *ctx, const char *text);
void fw_options_write_help(const fw_config_t *defaults, fw_put_fn put, void *ctx);

/* After the last option: the settings that hold together (the foot: a sole
 * that carries the robot, its boundary on it) checked and applied. 0, or
 * -1 with a message naming the option and its range in err. */
int fw_options_finish(fw_config_t *cfg, char *err, size_t err_len);

/* The node's defaults, as a start without options makes them. */
void fw_options_defaults(fw_config_t *cfg);

/* A key file's text, 32 hex digits and an optional newline, into key:
 * 1, or 0 (key zeroed) for anything else. */
int fw_options_key_hex(const char *text, size_t len, uint8_t key[FW_KEY_LEN]);

/* 1 and *out: text is a whole decimal number (sign, digits, point,
 * exponent) within [lo, hi]; 0 otherwise. The options' one parser, for
 * the ports' own options too. */
int fw_options_number(const char *text, real_t lo, real_t hi, real_t *out);

/* The options of a node on a bus (biped-fw on SocketCAN and on the MCU):
 * the controller's above and the loop's, each with one range on every host. */
typedef struct {
    fw_config_t cfg;
    fw_loop_opts_t loop;
    const char *key_path;       /* --key FILE: the port reads it, its own way */
    int quiet;                  /* --quiet: no progress */
    int check;                  /* --check: the options checked, nothing run */
    int list_params;            /* --list-params: the parameters printed, nothing run */
} fw_node_options_t;

/* Lines for the help of a node on a bus, before the controller's. */
extern const char fw_node_options_help[];

/* A port's own option: 2 taken with its value, 1 taken alone, 0 not the
 * port's, -1 a bad value (err says why). */
typedef int (*fw_port_option_fn)(void *ctx, const char *name, const char *value, char *err, size_t err_len);

/* argv into o (defaults first), every option the node's or, through
 * port_option, the port's; then fw_options_finish. 0, 1 for --help (the
 * port prints its usage), or -1 with a message in err. */
int fw_options_parse(fw_node_options_t *o, int argc, char **argv, fw_port_option_fn port_option, void *ctx,
                     char *err, size_t err_len);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_APP_FW_OPTIONS_H */
