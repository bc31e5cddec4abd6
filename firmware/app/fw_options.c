#include "fw_options.h"

#include "fw_params.h"

#include <stdint.h>
#include <string.h>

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
    if (*c != '\0' || exp10 > 38 || exp10 < -38) {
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

/* The named options: each sets one table row (its range, its unit and its
 * integer check are the row's), by a number or by one of its choices,
 * which stand for 0, 1, ... in order. */
typedef struct {
    const char *option;
    const char *param;
    const char *choices;        /* "off|on": the value's names; NULL: a number */
} fw_alias_t;

static const fw_alias_t k_aliases[] = {
    { "--mode", "fw_app.walk_at_start", "stand|walk" },
    { "--comp", "zmp_comp.enabled", "off|on" },
    { "--modulation", "walk_ctrl.modulation", "off|on" },
    { "--balance", "walk_ctrl.balance", "paper|dcm" },
    { "--stepping", "step_adjust.enabled", "off|on" },
    { "--step-timing", "step_adjust.timing", "off|on|adapt" },
    { "--comp-lift", "zmp_comp.lift", "paper|planned" },
    { "--steps", "gait.n_steps", NULL },
    { "--hold-at", "fw_app.hold_at_s", NULL },
    { "--touchdown-depth", "gait.touchdown_depth_m", NULL },
    { "--step-length", "gait.step_len_m", NULL },
    { "--single-support", "gait.t_ss_s", NULL },
    { "--double-support", "gait.t_ds_s", NULL },
    { "--base-height", "gait.base_z_m", NULL },
    { "--base-omega-x", "walk_ctrl.base_omega_rad_s.x", NULL },
    { "--base-zeta", "walk_ctrl.base_zeta", NULL },
    { "--dcm-gain", "dcm.gain", NULL },
    { "--step-gain", "step_adjust.step_gain_ahead", NULL },
    { "--comp-gain", "zmp_comp.k_gain", NULL },
    { "--comp-brake", "zmp_comp.brake_m_s2", NULL },
    { "--comp-hold", "zmp_comp.hold_s", NULL },
    { "--foot-heel", "fw_app.foot.heel_m", NULL },
    { "--foot-toe", "fw_app.foot.toe_m", NULL },
    { "--foot-boundary", "fw_app.foot.boundary_m", NULL },
};

#define N_ALIASES (sizeof(k_aliases) / sizeof(k_aliases[0]))

/* The index of value among "a|b|c", or -1. */
static int choice_index(const char *choices, const char *value)
{
    int index = 0;
    const char *c = choices;
    while (value) {
        size_t n = 0;
        while (c[n] && c[n] != '|') {
            ++n;
        }
        if (strncmp(c, value, n) == 0 && value[n] == '\0') {
            return index;
        }
        if (!c[n]) {
            return -1;
        }
        c += n + 1;
        ++index;
    }
    return -1;
}

/* The name of choice `index` of "a|b|c" into buf. */
static void choice_name(const char *choices, int index, char *buf, size_t len)
{
    const char *c = choices;
    for (; index > 0 && *c; ++c) {
        index -= *c == '|';
    }
    size_t n = 0;
    for (; c[n] && c[n] != '|' && n + 1 < len; ++n) {
        buf[n] = c[n];
    }
    buf[n] = '\0';
}

/* "NAME needs ..., got 'VALUE'" for a row set to what it cannot take;
 * by a named option, "OPTION (NAME) needs ...". */
static void refuse(const fw_param_t *p, int why, const char *option, const char *value, char *err, size_t err_len)
{
    char name[FW_PARAM_NAME_MAX], range[64];
    fw_param_name(p, name, sizeof(name));
    fw_param_range(p, range, sizeof(range));
    const int derived = why == FW_PARAM_DERIVED;
    const char *const pieces[] = { option ? option : "", option ? " (" : "", name, option ? ")" : "",
                                   derived ? " is derived (the node or the robot model sets it), not set by name"
                                           : " needs ",
                                   derived ? "" : range, ", got '", value ? value : "", "'" };
    compose(err, err_len, pieces, sizeof(pieces) / sizeof(pieces[0]));
}

/* text as p's value: 2 (the option and its value taken), or -1. */
static int set_row(fw_config_t *cfg, const fw_param_t *p, const char *option, const char *text, char *err,
                   size_t err_len)
{
    real_t v = R(0.0f);
    const int parsed = text != NULL && parse_decimal(text, &v);
    const int r = parsed ? fw_param_set(cfg, p, v) : FW_PARAM_RANGE;
    if (r != FW_PARAM_OK) {
        refuse(p, r, option, text, err, err_len);
        return -1;
    }
    return 2;
}

static int apply_alias(fw_config_t *cfg, const fw_alias_t *a, const char *value, char *err, size_t err_len)
{
    fw_param_t row;
    const fw_param_t *p = &row;
    if (!fw_param_find(a->param, &row)) {   /* every alias names a row (tests/test_params.py) */
        bad_value(err, err_len, a->option, "a row that this build has", a->param);
        return -1;
    }
    if (!a->choices) {
        return set_row(cfg, p, a->option, value, err, err_len);
    }
    const int w = choice_index(a->choices, value);
    if (w < 0) {
        char needs[40];
        size_t n = 0;
        for (const char *c = a->choices; *c && n + 5 < sizeof(needs); ++c) {
            if (*c == '|') {
                memcpy(&needs[n], " or ", 4);
                n += 4;
            } else {
                needs[n++] = *c;
            }
        }
        needs[n] = '\0';
        bad_value(err, err_len, a->option, needs, value);
        return -1;
    }
    (void)fw_param_set(cfg, p, (real_t)w);
    return 2;
}

/* --set NAME=VALUE. */
static int apply_set(fw_config_t *cfg, const char *value, char *err, size_t err_len)
{
    const char *eq = value ? strchr(value, '=') : NULL;
    char name[FW_PARAM_NAME_MAX];
    const size_t n = eq ? (size_t)(eq - value) : 0u;
    if (!eq || n == 0u || n >= sizeof(name)) {
        bad_value(err, err_len, "--set", "NAME=VALUE", value);
        return -1;
    }
    memcpy(name, value, n);
    name[n] = '\0';
    fw_param_t p;
    if (!fw_param_find(name, &p)) {
        const char *const pieces[] = { "--set: no parameter '", name, "' (--list-params lists them)" };
        compose(err, err_len, pieces, sizeof(pieces) / sizeof(pieces[0]));
        return -1;
    }
    return set_row(cfg, &p, NULL, eq + 1, err, err_len);
}

int fw_options_apply(fw_config_t *cfg, const char *name, const char *value, char *err, size_t err_len)
{
    if (strcmp(name, "--set") == 0) {
        return apply_set(cfg, value, err, err_len);
    }
    if (strcmp(name, "--no-autostart") == 0) {
        cfg->autostart = 0;
        return 1;
    }
    for (size_t i = 0; i < N_ALIASES; ++i) {
        if (strcmp(name, k_aliases[i].option) == 0) {
            return apply_alias(cfg, &k_aliases[i], value, err, err_len);
        }
    }
    return 0;
}

/* One help line: the option, padded to the description's column. */
static void help_line(fw_put_fn put, void *ctx, const char *left, const char *const *right, size_t n)
{
    char line[160];
    size_t at = 0;
    for (const char *c = left; *c && at < 80; ++c) {
        line[at++] = *c;
    }
    do {
        line[at++] = ' ';
    } while (at < 24);
    for (size_t i = 0; i < n; ++i) {
        for (const char *c = right[i]; *c && at + 2 < sizeof(line); ++c) {
            line[at++] = *c;
        }
    }
    line[at++] = '\n';
    line[at] = '\0';
    put(ctx, line);
}

void fw_options_write_help(const fw_config_t *defaults, fw_put_fn put, void *ctx)
{
    static const char *const set_text[] = { "any parameter by name (repeatable; --list-params: every name,",
                                            "unit, range and default). These set one each:" };
    help_line(put, ctx, "  --set NAME=VALUE", set_text, 1);
    help_line(put, ctx, "", &set_text[1], 1);
    for (size_t i = 0; i < N_ALIASES; ++i) {
        const fw_alias_t *a = &k_aliases[i];
        fw_param_t row;
        const fw_param_t *p = &row;
        if (!fw_param_find(a->param, &row)) {
            continue;
        }
        char left[48], range[64], def[16];
        const char *const head[] = { "  ", a->option, " ", a->choices ? a->choices : (fw_param_integer(p) ? "N" : "X") };
        compose(left, sizeof(left), head, 4);
        fw_param_range(p, range, sizeof(range));
        fw_format_real(fw_param_get(defaults, p), def, sizeof(def));
        if (a->choices) {
            choice_name(a->choices, (int)fw_param_get(defaults, p), def, sizeof(def));
        }
        const char *const right[] = { a->param, a->choices ? "" : ": ", a->choices ? "" : range, " (default ", def,
                                      ")" };
        help_line(put, ctx, left, right, 6);
    }
    static const char *const no_auto[] = { "fw_app.autostart=0: stay in STANDBY until FW_CMD says STAND" };
    help_line(put, ctx, "  --no-autostart", no_auto, 1);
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
    const int rule = fw_foot_rule(f);
    if (rule == FW_FOOT_BAD_LENGTH) {
        static const char *const pieces[] = { "--foot-heel + --foot-toe needs a sole of 0.06..0.25 m to carry "
                                              "the robot" };
        compose(err, err_len, pieces, 1);
        return -1;
    }
    if (rule == FW_FOOT_BAD_BOUNDARY) {
        char hi[8];
        format_m(f->toe_m - FW_FOOT_BOUNDARY_INSET_M, hi);
        const char *const pieces[] = { "--foot-boundary needs 0.005..", hi, " m: on the sole, 1 cm inside its toe" };
        compose(err, err_len, pieces, sizeof(pieces) / sizeof(pieces[0]));
        return -1;
    }
    fw_config_apply_foot(cfg);
    return 0;
}

void fw_options_defaults(fw_config_t *cfg)
{
    char err[8];
    fw_config_default(cfg);
    (void)fw_options_finish(cfg, err, sizeof(err));   /* the default foot holds */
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

const char fw_node_options_help[] =
    "  --cycles N            run N control cycles, 1..16000000, then exit (default: until stopped)\n"
    "  --duration S          run S seconds of control time, 0.001..16000, then exit\n"
    "  --fb-timeout-ms N     lockstep: how long to wait for a cycle's feedback, 1..60000 (default 200)\n"
    "  --boot-timeout-s S    how long to wait for the devices' first answer, 0.001..3600 (default 10)\n"
    "  --key FILE            FW_CMD's AES-128 key, 32 hex digits, in a file of mode 0600\n"
    "                        (biped-hil keygen FILE); without it no FW_CMD is taken\n"
    "  --quiet               no progress\n"
    "  --check               check the options and exit (0: they hold, 2: a message says why)\n"
    "  --list-params         every parameter as JSON: name, unit, range, default, settable\n";

/* Whole numbers within float's exact integers (2^24), as the MCU holds them. */
static int count_in(const char *text, real_t lo, real_t hi, real_t *out)
{
    return fw_options_number(text, lo, hi, out) && *out == (real_t)(int32_t)*out;
}

/* The loop's options that take a value: 2 taken, 0 not one, -1 bad. */
static int apply_loop_number(fw_loop_opts_t *o, const char *name, const char *value, char *err, size_t err_len)
{
    real_t v;
    const char *needs;
    if (strcmp(name, "--cycles") == 0) {
        needs = "an integer 1..16000000";
        if (count_in(value, R(1.0f), R(16000000.0f), &v)) {
            o->cycles = (int32_t)v;
            return 2;
        }
    } else if (strcmp(name, "--duration") == 0) {
        needs = "seconds 0.001..16000";
        if (fw_options_number(value, R(0.001f), R(16000.0f), &v)) {
            o->cycles = (int32_t)(v * R(1000.0f) + R(0.5f));
            return 2;
        }
    } else if (strcmp(name, "--fb-timeout-ms") == 0) {
        needs = "an integer 1..60000";
        if (count_in(value, R(1.0f), R(60000.0f), &v)) {
            o->fb_timeout_ms = (uint32_t)v;
            return 2;
        }
    } else if (strcmp(name, "--boot-timeout-s") == 0) {
        needs = "seconds 0.001..3600";
        if (fw_options_number(value, R(0.001f), R(3600.0f), &v)) {
            o->boot_timeout_ms = (uint32_t)(v * R(1000.0f) + R(0.5f));
            return 2;
        }
    } else {
        return 0;
    }
    bad_value(err, err_len, name, needs, value);
    return -1;
}

/* The node's flags and --key: 2 or 1 taken, 0 not one, -1 bad. */
static int apply_node_flag(fw_node_options_t *o, const char *name, const char *value, char *err, size_t err_len)
{
    if (strcmp(name, "--key") == 0) {
        if (!value) {
            bad_value(err, err_len, name, "a key file", value);
            return -1;
        }
        o->key_path = value;
        return 2;
    }
    int *const flags[] = { &o->quiet, &o->check, &o->list_params };
    static const char *const k_flags[] = { "--quiet", "--check", "--list-params" };
    for (size_t i = 0; i < sizeof(k_flags) / sizeof(k_flags[0]); ++i) {
        if (strcmp(name, k_flags[i]) == 0) {
            *flags[i] = 1;
            return 1;
        }
    }
    return 0;
}

/* One option at argv[i]: the arguments it took, or -1. */
static int apply_node_option(fw_node_options_t *o, const char *name, const char *value, fw_port_option_fn port_option,
                             void *ctx, char *err, size_t err_len)
{
    int r = fw_options_apply(&o->cfg, name, value, err, err_len);
    if (r != 0) {
        return r;
    }
    if ((r = apply_loop_number(&o->loop, name, value, err, err_len)) != 0 ||
        (r = apply_node_flag(o, name, value, err, err_len)) != 0) {
        return r;
    }
    r = port_option ? port_option(ctx, name, value, err, err_len) : 0;
    if (r == 0) {
        const char *const pieces[] = { name[0] == '-' ? "unknown option '" : "unexpected argument '", name,
                                       "' (see --help)" };
        compose(err, err_len, pieces, sizeof(pieces) / sizeof(pieces[0]));
        return -1;
    }
    return r;
}

int fw_options_parse(fw_node_options_t *o, int argc, char **argv, fw_port_option_fn port_option, void *ctx,
                     char *err, size_t err_len)
{
    memset(o, 0, sizeof(*o));
    fw_config_default(&o->cfg);
    fw_loop_opts_default(&o->loop);
    for (int i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--help") == 0) {
            return 1;
        }
        const int r = apply_node_option(o, argv[i], i + 1 < argc ? argv[i + 1] : NULL, port_option, ctx, err, err_len);
        if (r < 0) {
            return -1;
        }
        i += r - 1;
    }
    return fw_options_finish(&o->cfg, err, err_len);
}
