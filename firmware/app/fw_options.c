#include "fw_options.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char fw_options_help[] =
    "  --mode stand|walk     what the controller starts (default stand: the posture controller;\n"
    "                        walk: the paper's walking controller, GCIPM gait)\n"
    "  --modulation on|off   impedance modulation at touchdown (default on; off: the ablation)\n"
    "  --steps N             steps of the walk, 0..1000 (default 12; 0: stand under the walking\n"
    "                        controller's base impedance)\n"
    "  --hold-at S           freeze the gait reference at gait time S (e.g. 0.975: mid first\n"
    "                        single support, balancing on the left foot)\n"
    "  --touchdown-depth M   how far below the pad surface the swing path sets a foot down,\n"
    "                        0..0.009 m (default 0.002; deeper lands harder)\n";

static int number(const char *text, double lo, double hi, double *out)
{
    char *end = NULL;
    errno = 0;
    *out = strtod(text, &end);
    return errno == 0 && end != text && *end == '\0' && *out >= lo && *out <= hi;
}

static int on_off(const char *text, int *out)
{
    if (strcmp(text, "on") == 0) {
        *out = 1;
        return 1;
    }
    if (strcmp(text, "off") == 0) {
        *out = 0;
        return 1;
    }
    return 0;
}

int fw_options_apply(fw_config_t *cfg, const char *name, const char *value, char *err, size_t err_len)
{
    double v;
    int b;
    if (strcmp(name, "--mode") == 0) {
        if (value && strcmp(value, "stand") == 0) {
            cfg->start_state = FW_STATE_STAND;
        } else if (value && strcmp(value, "walk") == 0) {
            cfg->start_state = FW_STATE_WALK;
        } else {
            snprintf(err, err_len, "--mode needs stand or walk, got '%s'", value ? value : "");
            return -1;
        }
        return 1;
    }
    if (strcmp(name, "--modulation") == 0) {
        if (!value || !on_off(value, &b)) {
            snprintf(err, err_len, "--modulation needs on or off, got '%s'", value ? value : "");
            return -1;
        }
        cfg->walk.modulation = b;
        return 1;
    }
    if (strcmp(name, "--steps") == 0) {
        if (!value || !number(value, 0.0, 1000.0, &v) || v != (double)(int)v) {
            snprintf(err, err_len, "--steps needs an integer 0..1000, got '%s'", value ? value : "");
            return -1;
        }
        cfg->gait.n_steps = (int)v;
        return 1;
    }
    if (strcmp(name, "--hold-at") == 0) {
        if (!value || !number(value, 0.0, 1.0e5, &v)) {
            snprintf(err, err_len, "--hold-at needs seconds >= 0, got '%s'", value ? value : "");
            return -1;
        }
        cfg->hold_at_s = (real_t)v;
        return 1;
    }
    if (strcmp(name, "--touchdown-depth") == 0) {
        if (!value || !number(value, 0.0, 0.009, &v)) {
            snprintf(err, err_len, "--touchdown-depth needs 0..0.009 m, got '%s'", value ? value : "");
            return -1;
        }
        cfg->gait.touchdown_depth_m = (real_t)v;
        return 1;
    }
    if (strcmp(name, "--touchdown-depth") == 0) {
        if (!value || !number(value, 0.0, 0.009, &v)) {
            snprintf(err, err_len, "--touchdown-depth needs 0..0.009 m, got '%s'", value ? value : "");
            return -1;
        }
        cfg->gait.touchdown_depth_m = (real_t)v;
        return 1;
    }
    return 0;
}
