#include "fw_options.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char fw_options_help[] =
    "  --mode stand|walk     what the controller starts (default stand: the posture controller;\n"
    "                        walk: the paper's walking controller, GCIPM gait)\n"
    "  --modulation on|off   impedance modulation at touchdown (default on; off: the ablation)\n"
    "  --comp on|off         the on-line ZMP compensator at start (default on; FW_CMD switches it)\n"
    "  --steps N             steps of the walk, 0..1000 (default 12; 0: stand under the walking\n"
    "                        controller's base impedance)\n"
    "  --hold-at S           freeze the gait reference at gait time S (e.g. 0.975: mid first\n"
    "                        single support, balancing on the left foot)\n"
    "  --touchdown-depth M   how far below the pad surface the swing path sets a foot down,\n"
    "                        0..0.009 m (default 0.002; deeper lands harder)\n"
    "  --step-length M       the walk's step, 0..0.3 m (default 0.12)\n"
    "  --single-support S    each single support, 0.2..1 s (default 0.55)\n"
    "  --double-support S    each double support between steps, 0.02..0.5 s (default 0.10)\n"
    "  --base-height M       the base's height while walking, 0.45..0.62 m (default 0.58; the legs\n"
    "                        reach 0.65 m straight)\n"
    "  --base-omega-x W      the base impedance's natural frequency in x, 0.5..20 rad/s (default 8:\n"
    "                        K0 = M0 W^2), fixed for the walk as in the paper\n"
    "  --base-zeta Z         the base impedance's damping ratio, every axis, 0.1..5 (default 1)\n"
    "  --balance paper|dcm   how the base's x acceleration is chosen (default paper: the base\n"
    "                        impedance above; dcm: the capture point's CoP law, beyond the paper)\n"
    "  --dcm-gain K          the DCM law's CoP per DCM error, 1..10 (default 5)\n"
    "  --stepping on|off     capture-point stepping: each landing re-planned from the measured DCM\n"
    "                        (default off: the paper's fixed footholds; beyond the paper)\n"
    "  --step-gain G         with --stepping: a step ahead moves G times the predicted DCM error,\n"
    "                        0.5..2 (default 1: onto the predicted capture point)\n"
    "  --step-timing on|off  with --stepping: a swing lands sooner where the legs cannot reach the\n"
    "                        capture point at its planned landing (default on)\n";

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
    if (strcmp(name, "--balance") == 0) {
        if (value && strcmp(value, "paper") == 0) {
            cfg->walk.balance = WALK_BALANCE_PAPER;
        } else if (value && strcmp(value, "dcm") == 0) {
            cfg->walk.balance = WALK_BALANCE_DCM;
        } else {
            snprintf(err, err_len, "--balance needs paper or dcm, got '%s'", value ? value : "");
            return -1;
        }
        return 1;
    }
    /* The switches: on or off, and where the value goes. */
    int *const switches[] = { &cfg->comp.enabled, &cfg->walk.modulation, &cfg->step_adjust.enabled,
                              &cfg->step_adjust.timing };
    static const char *const k_switches[] = { "--comp", "--modulation", "--stepping", "--step-timing" };
    for (size_t i = 0; i < sizeof(k_switches) / sizeof(k_switches[0]); ++i) {
        if (strcmp(name, k_switches[i]) != 0) {
            continue;
        }
        if (!value || !on_off(value, &b)) {
            snprintf(err, err_len, "%s needs on or off, got '%s'", name, value ? value : "");
            return -1;
        }
        *switches[i] = b;
        return 1;
    }
    /* The numeric options: a range, a message, and where the value goes. */
    static const struct {
        const char *name;
        double lo, hi;
        int integer;
        const char *needs;
    } k_numbers[] = {
        { "--steps", 0.0, 1000.0, 1, "an integer 0..1000" },
        { "--hold-at", 0.0, 1.0e5, 0, "seconds >= 0" },
        { "--touchdown-depth", 0.0, 0.009, 0, "0..0.009 m" },
        /* The gait planner's own ranges (gait.h), the base height narrowed
         * to what the legs reach with the knee bent. */
        { "--step-length", 0.0, 0.3, 0, "0..0.3 m" },
        { "--single-support", 0.2, 1.0, 0, "0.2..1 s" },
        { "--double-support", 0.02, 0.5, 0, "0.02..0.5 s" },
        { "--base-height", 0.45, 0.62, 0, "0.45..0.62 m" },
        { "--base-omega-x", 0.5, 20.0, 0, "0.5..20 rad/s" },
        { "--base-zeta", 0.1, 5.0, 0, "0.1..5" },
        { "--dcm-gain", 1.0, 10.0, 0, "1..10" },
        { "--step-gain", 0.5, 2.0, 0, "0.5..2" },
    };
    for (size_t i = 0; i < sizeof(k_numbers) / sizeof(k_numbers[0]); ++i) {
        if (strcmp(name, k_numbers[i].name) != 0) {
            continue;
        }
        if (!value || !number(value, k_numbers[i].lo, k_numbers[i].hi, &v) ||
            (k_numbers[i].integer && v != (double)(int)v)) {
            snprintf(err, err_len, "%s needs %s, got '%s'", name, k_numbers[i].needs, value ? value : "");
            return -1;
        }
        switch (i) {
        case 0: cfg->gait.n_steps = (int)v; break;
        case 1: cfg->hold_at_s = (real_t)v; break;
        case 2: cfg->gait.touchdown_depth_m = (real_t)v; break;
        case 3: cfg->gait.step_len_m = (real_t)v; break;
        case 4: cfg->gait.t_ss_s = (real_t)v; break;
        case 5: cfg->gait.t_ds_s = (real_t)v; break;
        case 6: cfg->gait.base_z_m = (real_t)v; break;
        case 7:
            cfg->walk.base_stiffness[WALK_AX_X] = cfg->walk.base_mass[WALK_AX_X] * (real_t)v * (real_t)v;
            break;
        case 8: cfg->walk.base_zeta = (real_t)v; break;
        case 9: cfg->walk.dcm.gain = (real_t)v; break;
        default: cfg->step_adjust.step_gain_ahead = (real_t)v; break;
        }
        return 1;
    }
    return 0;
}
