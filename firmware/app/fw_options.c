#include "fw_options.h"

#include <stdint.h>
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
    "                        capture point at its planned landing (default on)\n"
    "  --comp-lift paper|planned  the compensator's lift: paper (default), Eq. 13 as written;\n"
    "                        planned keeps it while the ZMP is outside and brakes in the return\n"
    "  --comp-gain K         K_gain of Eq. 13, 0..600 (default 3; FW_CMD sets it at run time)\n"
    "  --comp-brake A        planned: the return's braking, 0.1..20 m/s2 (default 6)\n"
    "  --comp-hold S         planned: the lift kept within its stroke for S more, 0.02..1 s (default 0.15)\n"
    "  --foot-heel M         the sole behind the ankle, 0..0.1 m (default 0.05: the centred foot)\n"
    "  --foot-toe M          the sole ahead of the ankle, 0.03..0.2 m (default 0.05); heel + toe\n"
    "                        0.06..0.25 m, the least sole that balances the robot\n"
    "  --foot-boundary M     x_zmp,b, the ZMP band's front edge ahead of the ankle, 0.005 m up to\n"
    "                        1 cm inside the toe (default 0.035; the band's width behind it)\n";

/* Without strtod, whose double arithmetic a Cortex-M4F does in software: up to
 * nine significant digits times one power of ten (exact in float to 10^10), so the
 * options' values, up to seven digits, round once; longer ones can be ulps off. */
static int parse_decimal(const char *text, real_t *out)
{
    const char *c = text;
    const int negative = *c == '-';
    if (*c == '-' || *c == '+') {
        ++c;
    }
    uint32_t mant = 0u;
    int digits = 0, significant = 0, exp10 = 0;
    for (int frac = 0;; ++c) {
        if (*c == '.' && !frac) {
            frac = 1;
            continue;
        }
        if (*c < '0' || *c > '9') {
            break;
        }
        ++digits;
        if (significant < 9) {
            mant = mant * 10u + (uint32_t)(*c - '0');
            significant += mant != 0u;
            exp10 -= frac;
        } else {
            exp10 += !frac;
        }
    }
    if (digits == 0) {
        return 0;
    }
    if (*c == 'e' || *c == 'E') {
        ++c;
        const int eneg = *c == '-';
        if (*c == '-' || *c == '+') {
            ++c;
        }
        int e = 0, edigits = 0;
        for (; *c >= '0' && *c <= '9'; ++c, ++edigits) {
            e = e < 1000 ? e * 10 + (*c - '0') : e;
        }
        if (edigits == 0) {
            return 0;
        }
        exp10 += eneg ? -e : e;
    }
    if (*c != '\0' || exp10 > 38 || exp10 < -45) {
        return 0;
    }
    real_t p10 = R(1.0f);
    for (int k = exp10 < 0 ? -exp10 : exp10; k > 0; --k) {
        p10 *= R(10.0f);
    }
    const real_t m = (real_t)mant;
    *out = exp10 < 0 ? m / p10 : m * p10;
    if (negative) {
        *out = -*out;
    }
    return 1;
}

int fw_options_number(const char *text, real_t lo, real_t hi, real_t *out)
{
    return text != NULL && parse_decimal(text, out) && *out >= lo && *out <= hi;
}

/* err = the pieces, in order, cut to err_len (no printf on the node). */
static void compose(char *err, size_t err_len, const char *const *pieces, size_t n)
{
    size_t at = 0;
    if (err_len == 0) {
        return;
    }
    for (size_t i = 0; i < n; ++i) {
        for (const char *c = pieces[i]; *c && at + 1 < err_len; ++c) {
            err[at++] = *c;
        }
    }
    err[at] = '\0';
}

static void bad_value(char *err, size_t err_len, const char *name, const char *needs, const char *value)
{
    const char *const pieces[] = { name, " needs ", needs, ", got '", value ? value : "", "'" };
    compose(err, err_len, pieces, sizeof(pieces) / sizeof(pieces[0]));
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

/* Each apply_* returns 1 applied, -1 refused (err says why), 0 not its
 * option. */

/* 0 or 1: which of the two names value is; -1: neither (or no value). */
static int which_of(const char *value, const char *first, const char *second)
{
    if (value && strcmp(value, first) == 0) {
        return 0;
    }
    return (value && strcmp(value, second) == 0) ? 1 : -1;
}

/* The options that name one of two values. */
static int apply_choice(fw_config_t *cfg, const char *name, const char *value, char *err, size_t err_len)
{
    const char *needs;
    int w;
    if (strcmp(name, "--mode") == 0) {
        needs = "stand or walk";
        if ((w = which_of(value, "stand", "walk")) >= 0) {
            cfg->start_state = w ? FW_STATE_WALK : FW_STATE_STAND;
        }
    } else if (strcmp(name, "--balance") == 0) {
        needs = "paper or dcm";
        if ((w = which_of(value, "paper", "dcm")) >= 0) {
            cfg->walk.balance = w ? WALK_BALANCE_DCM : WALK_BALANCE_PAPER;
        }
    } else if (strcmp(name, "--comp-lift") == 0) {
        needs = "paper or planned";
        if ((w = which_of(value, "paper", "planned")) >= 0) {
            cfg->comp.lift = w ? ZC_LIFT_PLANNED : ZC_LIFT_PAPER;
        }
    } else {
        return 0;
    }
    if (w < 0) {
        bad_value(err, err_len, name, needs, value);
        return -1;
    }
    return 1;
}

/* The switches: on or off, and where the value goes. */
static int apply_switch(fw_config_t *cfg, const char *name, const char *value, char *err, size_t err_len)
{
    int *const switches[] = { &cfg->comp.enabled, &cfg->walk.modulation, &cfg->step_adjust.enabled,
                              &cfg->step_adjust.timing };
    static const char *const k_switches[] = { "--comp", "--modulation", "--stepping", "--step-timing" };
    for (size_t i = 0; i < sizeof(k_switches) / sizeof(k_switches[0]); ++i) {
        if (strcmp(name, k_switches[i]) != 0) {
            continue;
        }
        int b;
        if (!value || !on_off(value, &b)) {
            bad_value(err, err_len, name, "on or off", value);
            return -1;
        }
        *switches[i] = b;
        return 1;
    }
    return 0;
}

/* The numeric options: a range, a message, and where the value goes. */
enum {
    OPT_STEPS, OPT_HOLD_AT, OPT_TOUCHDOWN_DEPTH, OPT_STEP_LENGTH, OPT_SINGLE_SUPPORT, OPT_DOUBLE_SUPPORT,
    OPT_BASE_HEIGHT, OPT_BASE_OMEGA_X, OPT_BASE_ZETA, OPT_DCM_GAIN, OPT_STEP_GAIN, OPT_FOOT_HEEL, OPT_FOOT_TOE,
    OPT_FOOT_BOUNDARY, OPT_COMP_GAIN, OPT_COMP_BRAKE, OPT_COMP_HOLD, OPT_NUMBERS
};

static const struct {
    const char *name;
    real_t lo, hi;
    int integer;
    const char *needs;
} k_numbers[OPT_NUMBERS] = {
    [OPT_STEPS] = { "--steps", R(0.0f), R(1000.0f), 1, "an integer 0..1000" },
    [OPT_HOLD_AT] = { "--hold-at", R(0.0f), R(1.0e5f), 0, "seconds >= 0" },
    [OPT_TOUCHDOWN_DEPTH] = { "--touchdown-depth", R(0.0f), R(0.009f), 0, "0..0.009 m" },
    /* The gait planner's own ranges (gait.h), the base height narrowed to
     * what the legs reach with the knee bent. */
    [OPT_STEP_LENGTH] = { "--step-length", R(0.0f), R(0.3f), 0, "0..0.3 m" },
    [OPT_SINGLE_SUPPORT] = { "--single-support", R(0.2f), R(1.0f), 0, "0.2..1 s" },
    [OPT_DOUBLE_SUPPORT] = { "--double-support", R(0.02f), R(0.5f), 0, "0.02..0.5 s" },
    [OPT_BASE_HEIGHT] = { "--base-height", R(0.45f), R(0.62f), 0, "0.45..0.62 m" },
    [OPT_BASE_OMEGA_X] = { "--base-omega-x", R(0.5f), R(20.0f), 0, "0.5..20 rad/s" },
    [OPT_BASE_ZETA] = { "--base-zeta", R(0.1f), R(5.0f), 0, "0.1..5" },
    [OPT_DCM_GAIN] = { "--dcm-gain", R(1.0f), R(10.0f), 0, "1..10" },
    [OPT_STEP_GAIN] = { "--step-gain", R(0.5f), R(2.0f), 0, "0.5..2" },
    [OPT_FOOT_HEEL] = { "--foot-heel", FW_FOOT_HEEL_MIN_M, FW_FOOT_HEEL_MAX_M, 0, "0..0.1 m" },
    [OPT_FOOT_TOE] = { "--foot-toe", FW_FOOT_TOE_MIN_M, FW_FOOT_TOE_MAX_M, 0, "0.03..0.2 m" },
    [OPT_FOOT_BOUNDARY] = { "--foot-boundary", FW_FOOT_BOUNDARY_MIN_M, FW_FOOT_TOE_MAX_M, 0, "0.005..0.2 m" },
    [OPT_COMP_GAIN] = { "--comp-gain", R(0.0f), R(600.0f), 0, "0..600" },
    [OPT_COMP_BRAKE] = { "--comp-brake", R(0.1f), R(20.0f), 0, "0.1..20 m/s2" },
    [OPT_COMP_HOLD] = { "--comp-hold", R(0.02f), R(1.0f), 0, "0.02..1 s" },
};

static void set_number(fw_config_t *cfg, int which, real_t v)
{
    switch (which) {
    case OPT_STEPS: cfg->gait.n_steps = (int)v; break;
    case OPT_HOLD_AT: cfg->hold_at_s = v; break;
    case OPT_TOUCHDOWN_DEPTH: cfg->gait.touchdown_depth_m = v; break;
    case OPT_STEP_LENGTH: cfg->gait.step_len_m = v; break;
    case OPT_SINGLE_SUPPORT: cfg->gait.t_ss_s = v; break;
    case OPT_DOUBLE_SUPPORT: cfg->gait.t_ds_s = v; break;
    case OPT_BASE_HEIGHT: cfg->gait.base_z_m = v; break;
    case OPT_BASE_OMEGA_X:
        cfg->walk.base_omega_rad_s[WALK_AX_X] = v;
        cfg->walk.base_stiffness[WALK_AX_X] = cfg->walk.base_mass[WALK_AX_X] * v * v;
        break;
    case OPT_BASE_ZETA: cfg->walk.base_zeta = v; break;
    case OPT_DCM_GAIN: cfg->walk.dcm.gain = v; break;
    case OPT_FOOT_HEEL: cfg->foot.heel_m = v; break;
    case OPT_FOOT_TOE: cfg->foot.toe_m = v; break;
    case OPT_FOOT_BOUNDARY: cfg->foot.boundary_m = v; break;
    case OPT_COMP_GAIN: cfg->comp.k_gain = qr_from_real(v); break;
    case OPT_COMP_BRAKE: cfg->comp.brake_m_s2 = qr_from_real(v); break;
    case OPT_COMP_HOLD: cfg->comp.hold_s = qr_from_real(v); break;
    default: cfg->step_adjust.step_gain_ahead = v; break;
    }
}

static int apply_number(fw_config_t *cfg, const char *name, const char *value, char *err, size_t err_len)
{
    for (int i = 0; i < OPT_NUMBERS; ++i) {
        if (strcmp(name, k_numbers[i].name) != 0) {
            continue;
        }
        real_t v;
        if (!fw_options_number(value, k_numbers[i].lo, k_numbers[i].hi, &v) ||
            (k_numbers[i].integer && v != (real_t)(int)v)) {
            bad_value(err, err_len, name, k_numbers[i].needs, value);
            return -1;
        }
        set_number(cfg, i, v);
        return 1;
    }
    return 0;
}

int fw_options_apply(fw_config_t *cfg, const char *name, const char *value, char *err, size_t err_len)
{
    int r = apply_choice(cfg, name, value, err, err_len);
    if (r == 0) {
        r = apply_switch(cfg, name, value, err, err_len);
    }
    return r != 0 ? r : apply_number(cfg, name, value, err, err_len);
}

/* The number as the options print it: up to three decimals (no printf). */
static void format_m(real_t v, char *out)
{
    int mm = (int)(v * R(1000.0f) + R(0.5f));
    out[0] = (char)('0' + mm / 1000);
    out[1] = '.';
    for (int i = 4; i >= 2; --i, mm /= 10) {
        out[i] = (char)('0' + mm % 10);
    }
    out[5] = '\0';
}

int fw_options_finish(fw_config_t *cfg, char *err, size_t err_len)
{
    const fw_foot_t *f = &cfg->foot;
    const real_t len = f->heel_m + f->toe_m;
    if (len < FW_FOOT_LEN_MIN_M || len > FW_FOOT_LEN_MAX_M) {
        static const char *const pieces[] = { "--foot-heel + --foot-toe needs a sole of 0.06..0.25 m to carry "
                                              "the robot" };
        compose(err, err_len, pieces, 1);
        return -1;
    }
    if (f->boundary_m > f->toe_m - FW_FOOT_BOUNDARY_INSET_M) {
        char hi[8];
        format_m(f->toe_m - FW_FOOT_BOUNDARY_INSET_M, hi);
        const char *const pieces[] = { "--foot-boundary needs 0.005..", hi, " m: on the sole, 1 cm inside its toe" };
        compose(err, err_len, pieces, sizeof(pieces) / sizeof(pieces[0]));
        return -1;
    }
    fw_config_apply_foot(cfg);
    return 0;
}

static int hex_digit(char c)
{
    if (c >= '0' && c <= '9') {
        return c - '0';
    }
    if (c >= 'a' && c <= 'f') {
        return c - 'a' + 10;
    }
    if (c >= 'A' && c <= 'F') {
        return c - 'A' + 10;
    }
    return -1;
}

int fw_options_key_hex(const char *text, size_t len, uint8_t key[FW_KEY_LEN])
{
    if (len > 0 && text[len - 1] == '\n') {
        --len;
    }
    int ok = len == 2u * FW_KEY_LEN;
    for (size_t i = 0; ok && i < FW_KEY_LEN; ++i) {
        const int hi = hex_digit(text[2 * i]), lo = hex_digit(text[2 * i + 1]);
        ok = hi >= 0 && lo >= 0;
        key[i] = (uint8_t)(ok ? hi * 16 + lo : 0);
    }
    if (!ok) {
        memset(key, 0, FW_KEY_LEN);
    }
    return ok;
}
