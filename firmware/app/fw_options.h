/* The controller's command-line options, shared by the host ports
 * (biped-fw on SocketCAN and biped-inproc), so both read them alike.
 * Each option takes one value. */
#ifndef BIPED_APP_FW_OPTIONS_H
#define BIPED_APP_FW_OPTIONS_H

#include <stddef.h>

#include "fw_app.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Lines for a port's --help. */
extern const char fw_options_help[];

/* 1: `name` (with its leading dashes) is a controller option, and `value`
 * was applied to cfg; 0: not a controller option; -1: a bad value, with a
 * message naming the option and its accepted values in err. */
int fw_options_apply(fw_config_t *cfg, const char *name, const char *value, char *err, size_t err_len);

/* After the last option: the settings that hold together (the foot: a sole
 * that carries the robot, its boundary on it) checked and applied. 0, or
 * -1 with a message naming the option and its range in err. */
int fw_options_finish(fw_config_t *cfg, char *err, size_t err_len);

/* A key file's text, 32 hex digits and an optional newline, into key:
 * 1, or 0 (key zeroed) for anything else. */
int fw_options_key_hex(const char *text, size_t len, uint8_t key[FW_KEY_LEN]);

/* 1 and *out: text is a whole decimal number (sign, digits, point,
 * exponent) within [lo, hi]; 0 otherwise. The options' one parser, for
 * the ports' own options too. */
int fw_options_number(const char *text, real_t lo, real_t hi, real_t *out);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_APP_FW_OPTIONS_H */
