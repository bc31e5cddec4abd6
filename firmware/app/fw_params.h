/* The controller's parameters by name: every row of the core's parameter
 * tables and of the node's own (FW_CONFIG_TABLE), as `module.row`, e.g.
 * zmp_comp.k_gain or walk_ctrl.base_omega_rad_s.x, with the row's unit and
 * range. The names, ranges and kinds come from the tables themselves
 * (fw_params.c), so no range is typed twice; the command line (--set), a
 * scenario and the bus (PARAM_GET / PARAM_SET) all set them through here.
 */
#ifndef BIPED_APP_FW_PARAMS_H
#define BIPED_APP_FW_PARAMS_H

#include <stddef.h>
#include <stdint.h>

#include "fw_app.h"

#ifdef __cplusplus
extern "C" {
#endif

/* How a row is held in fw_config_t. */
enum { FW_PK_REAL = 0, FW_PK_INT, FW_PK_U32, FW_PK_QR, FW_PK_QDT };

/* A row the node or the robot model derives: listed, never set by name. */
#define FW_PF_DERIVED 1u

/* One row, as fw_param_at and fw_param_find describe it. */
typedef struct {
    const char *field;          /* as the table writes it, e.g. "tau_max_nm[JOINT_HIP]" */
    const char *unit;
    float lo, hi;
    uint16_t offset;            /* in fw_config_t */
    uint16_t index;             /* its place in the list: the bus's PARAM_* name it so */
    uint8_t module;             /* index into fw_param_modules */
    uint8_t kind;               /* FW_PK_* */
    uint8_t flags;              /* FW_PF_* */
} fw_param_t;

#define FW_PARAM_NAME_MAX 48u

extern const char *const fw_param_modules[];
size_t fw_params_count(void);
/* Row i into *out: 1, or 0 past the last. */
int fw_param_at(size_t i, fw_param_t *out);
/* The row called `name` ("module.row") into *out: 1, or 0 for none. */
int fw_param_find(const char *name, fw_param_t *out);
/* Its name: the module, a dot, the field with an index [PREFIX_SUFFIX]
 * written .suffix in lower case. The length written. */
size_t fw_param_name(const fw_param_t *p, char *buf, size_t len);
/* FNV-1a (32 bits) of its name: PARAM_VALUE's check that a row's index
 * names the row the asker means. */
uint32_t fw_param_hash(const fw_param_t *p);
/* 1: a whole number only (an int or a count). */
int fw_param_integer(const fw_param_t *p);
/* 0 for a row the node or the robot model derives (FW_PF_DERIVED, every
 * dt_s, and what the walk's start sets from the gait plan). */
int fw_param_settable(const fw_param_t *p);
real_t fw_param_get(const fw_config_t *cfg, const fw_param_t *p);

/* What fw_param_set says. */
enum { FW_PARAM_OK = 0, FW_PARAM_RANGE = 1, FW_PARAM_NOT_WHOLE = 2, FW_PARAM_DERIVED = 3 };
/* v into cfg's row, if within its range (and whole, where it must be);
 * the derived values that follow it are the caller's (fw_options_finish). */
int fw_param_set(fw_config_t *cfg, const fw_param_t *p, real_t v);

/* "LO..HI UNIT" (or "an integer LO..HI") into buf, without printf. */
void fw_param_range(const fw_param_t *p, char *buf, size_t len);
/* p as one JSON object (name, unit, min, max, integer, default, settable),
 * its default from `defaults`; what snprintf returns. Host ports only. */
int fw_param_format_json(const fw_param_t *p, const fw_config_t *defaults, char *buf, size_t len);

/* "params": {NAME: VALUE, ...} of every settable row of cfg that differs
 * from defaults, as JSON members; what snprintf would return. Host ports only. */
int fw_params_format_changed(const fw_config_t *cfg, const fw_config_t *defaults, char *buf, size_t len);

/* v as the options print it: up to six significant digits, no printf. */
void fw_format_real(real_t v, char *buf, size_t len);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_APP_FW_PARAMS_H */
