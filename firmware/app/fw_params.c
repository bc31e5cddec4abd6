#include "fw_params.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum {
    M_GAIT, M_GAIT_CONTACT, M_ESTIMATOR, M_ZMP, M_STAND, M_WALK, M_DCM, M_STEP, M_TIMING, M_COMP, M_NODE, M_COUNT
};

const char *const fw_param_modules[M_COUNT] = {
    "gait", "gait_contact", "estimator", "zmp", "stand_ctrl", "walk_ctrl", "dcm", "step_adjust", "step_timing",
    "zmp_comp", "fw_app",
};

/* Each table twice: its rows' numbers (12 bytes each on the MCU), and
 * their field names and units in one string, "field\0unit\0" per row in
 * the same order, so that no row pays for two pointers. */
typedef struct {
    float lo, hi;
    uint16_t offset;            /* in fw_config_t */
    uint8_t module;
    uint8_t kind;               /* FW_PK_*, FW_PF_DERIVED << 4 */
} row_t;

#define ENTRY(field, kind, lo, hi, flags) \
    { (float)(lo), (float)(hi), (uint16_t)offsetof(fw_config_t, AT field), MOD, (uint8_t)((kind) | (flags) << 4) },
#define ROW_R(field, def, unit, lo, hi, why) ENTRY(field, FW_PK_REAL, lo, hi, 0u)
#define ROW_I(field, def, unit, lo, hi, why) ENTRY(field, FW_PK_INT, lo, hi, 0u)
#define ROW_U(field, def, unit, lo, hi, why) ENTRY(field, FW_PK_U32, lo, hi, 0u)
#define ROW_D(field, unit, lo, hi, why) ENTRY(field, FW_PK_REAL, lo, hi, FW_PF_DERIVED)
#define ROW_Q(field, def, unit, lo, hi, why) ENTRY(field, FW_PK_QR, lo, hi, 0u)
#define ROW_T(field, def, unit, lo, hi, why) ENTRY(field, FW_PK_QDT, lo, hi, 0u)
#define ROW_QD(field, unit, lo, hi, why) ENTRY(field, FW_PK_QR, lo, hi, FW_PF_DERIVED)
#define ROW_PLACED(field, def, unit, why)
#define TEXT(field, def, unit, lo, hi, why) #field "\0" unit "\0"
#define TEXT_D(field, unit, lo, hi, why) #field "\0" unit "\0"

/* The names, in the order of k_rows below (tests/test_params.py holds the
 * two to one count). MOD and AT, the module's member of fw_config_t, are
 * defined around each table's rows. */
static const char k_text[] =
    GAIT_PARAM_TABLE(TEXT, TEXT, TEXT_D, ROW_PLACED) GAIT_CONTACT_PARAM_TABLE(TEXT, TEXT) EST_PARAM_TABLE(TEXT, TEXT)
    ZMP_PARAM_TABLE(TEXT, TEXT_D) STAND_PARAM_TABLE(TEXT, TEXT) WALK_PARAM_TABLE(TEXT, TEXT) DCM_PARAM_TABLE(TEXT, TEXT)
    SA_PARAM_TABLE(TEXT, TEXT) ST_PARAM_TABLE(TEXT, TEXT) ZC_PARAM_TABLE(TEXT, TEXT, TEXT, TEXT, TEXT_D, TEXT_D) FW_CONFIG_TABLE(TEXT, TEXT, TEXT);

static const row_t k_rows[] = {
#define MOD M_GAIT
#define AT gait.
    GAIT_PARAM_TABLE(ROW_R, ROW_I, ROW_D, ROW_PLACED)
#undef MOD
#undef AT
#define MOD M_GAIT_CONTACT
#define AT contact.
    GAIT_CONTACT_PARAM_TABLE(ROW_R, ROW_I)
#undef MOD
#undef AT
#define MOD M_ESTIMATOR
#define AT est.
    EST_PARAM_TABLE(ROW_R, ROW_I)
#undef MOD
#undef AT
#define MOD M_ZMP
#define AT zmp.
    ZMP_PARAM_TABLE(ROW_R, ROW_D)
#undef MOD
#undef AT
#define MOD M_STAND
#define AT stand.
    STAND_PARAM_TABLE(ROW_R, ROW_I)
#undef MOD
#undef AT
#define MOD M_WALK
#define AT walk.
    WALK_PARAM_TABLE(ROW_R, ROW_I)
#undef MOD
#undef AT
#define MOD M_DCM
#define AT walk.dcm.
    DCM_PARAM_TABLE(ROW_R, ROW_I)
#undef MOD
#undef AT
#define MOD M_STEP
#define AT step_adjust.
    SA_PARAM_TABLE(ROW_R, ROW_I)
#undef MOD
#undef AT
#define MOD M_TIMING
#define AT step_adjust.st.
    ST_PARAM_TABLE(ROW_R, ROW_I)
#undef MOD
#undef AT
#define MOD M_COMP
#define AT comp.
    ZC_PARAM_TABLE(ROW_Q, ROW_Q, ROW_T, ROW_I, ROW_QD, ROW_QD)
#undef MOD
#undef AT
#define MOD M_NODE
#define AT
    FW_CONFIG_TABLE(ROW_R, ROW_U, ROW_I)
#undef MOD
#undef AT
};

/* Rows the node sets itself: from the gait plan at the walk's start, and
 * the compensator's boundary from the foot (fw_app.foot.boundary_m). Every
 * dt_s is the control period, which the bus's SYNC fixes. */
static const char *const k_set_by_node[] = {
    "dcm.omega_rad_s", "step_adjust.omega_rad_s", "step_adjust.swing_height_m", "step_adjust.swing_com_ratio",
    "zmp_comp.boundary_m",
};

size_t fw_params_count(void)
{
    return sizeof(k_rows) / sizeof(k_rows[0]);
}

int fw_param_at(size_t i, fw_param_t *out)
{
    if (i >= fw_params_count()) {
        return 0;
    }
    const char *text = k_text;
    for (size_t k = 0; k < i; ++k) {
        text += strlen(text) + 1u;
        text += strlen(text) + 1u;
    }
    const row_t *r = &k_rows[i];
    out->field = text;
    out->unit = text + strlen(text) + 1u;
    out->lo = r->lo;
    out->hi = r->hi;
    out->offset = r->offset;
    out->module = r->module;
    out->kind = r->kind & 15u;
    out->flags = (uint8_t)(r->kind >> 4);
    out->index = (uint16_t)i;
    return 1;
}

static void put(char *buf, size_t len, size_t *n, char c)
{
    if (*n + 1u < len) {
        buf[*n] = c;
    }
    ++*n;
}

size_t fw_param_name(const fw_param_t *p, char *buf, size_t len)
{
    size_t n = 0;
    for (const char *c = fw_param_modules[p->module]; *c; ++c) {
        put(buf, len, &n, *c);
    }
    put(buf, len, &n, '.');
    for (const char *c = p->field; *c; ++c) {
        if (*c != '[') {
            put(buf, len, &n, *c);
            continue;
        }
        /* [WALK_AX_PITCH] -> .pitch */
        const char *end = strchr(c, ']');
        const char *s = end;
        while (s > c + 1 && s[-1] != '_') {
            --s;
        }
        put(buf, len, &n, '.');
        for (; s < end; ++s) {
            put(buf, len, &n, (char)(*s >= 'A' && *s <= 'Z' ? *s - 'A' + 'a' : *s));
        }
        c = end;
    }
    if (len > 0u) {
        buf[n < len ? n : len - 1u] = '\0';
    }
    return n;
}

static int derived(const fw_param_t *p)
{
    if (p->flags & FW_PF_DERIVED || strcmp(p->field, "dt_s") == 0) {
        return 1;
    }
    char name[FW_PARAM_NAME_MAX];
    fw_param_name(p, name, sizeof(name));
    for (size_t i = 0; i < sizeof(k_set_by_node) / sizeof(k_set_by_node[0]); ++i) {
        if (strcmp(name, k_set_by_node[i]) == 0) {
            return 1;
        }
    }
    return 0;
}

int fw_param_find(const char *name, fw_param_t *out)
{
    char buf[FW_PARAM_NAME_MAX];
    for (size_t i = 0; fw_param_at(i, out); ++i) {
        if (fw_param_name(out, buf, sizeof(buf)) < sizeof(buf) && strcmp(buf, name) == 0) {
            return 1;
        }
    }
    return 0;
}

uint32_t fw_param_hash(const fw_param_t *p)
{
    char name[FW_PARAM_NAME_MAX];
    uint32_t h = 2166136261u;
    fw_param_name(p, name, sizeof(name));
    for (const char *c = name; *c; ++c) {
        h = (h ^ (uint8_t)*c) * 16777619u;
    }
    return h;
}

int fw_param_integer(const fw_param_t *p)
{
    return p->kind == FW_PK_INT || p->kind == FW_PK_U32;
}

int fw_param_settable(const fw_param_t *p)
{
    return !derived(p);
}

real_t fw_param_get(const fw_config_t *cfg, const fw_param_t *p)
{
    const unsigned char *at = (const unsigned char *)cfg + p->offset;
    switch (p->kind) {
    case FW_PK_INT: return (real_t)*(const int *)(const void *)at;
    case FW_PK_U32: return (real_t)*(const uint32_t *)(const void *)at;
    case FW_PK_QR: return qr_to_real(*(const qr_t *)(const void *)at);
    case FW_PK_QDT: return qr_dt_to_real(*(const qr_dt_t *)(const void *)at);
    default: return *(const real_t *)(const void *)at;
    }
}

int fw_param_set(fw_config_t *cfg, const fw_param_t *p, real_t v)
{
    if (derived(p)) {
        return FW_PARAM_DERIVED;
    }
    if (!(v >= (real_t)p->lo && v <= (real_t)p->hi)) {
        return FW_PARAM_RANGE;
    }
    if (fw_param_integer(p) && v != (real_t)(int32_t)v) {
        return FW_PARAM_NOT_WHOLE;
    }
    unsigned char *at = (unsigned char *)cfg + p->offset;
    switch (p->kind) {
    case FW_PK_INT: *(int *)(void *)at = (int)v; break;
    case FW_PK_U32: *(uint32_t *)(void *)at = (uint32_t)v; break;
    case FW_PK_QR: *(qr_t *)(void *)at = qr_from_real(v); break;
    case FW_PK_QDT: *(qr_dt_t *)(void *)at = qr_dt_from_real(v); break;
    default: *(real_t *)(void *)at = v; break;
    }
    return FW_PARAM_OK;
}

static void append(char *buf, size_t len, size_t *n, const char *s)
{
    for (; *s; ++s) {
        put(buf, len, n, *s);
    }
    if (len > 0u) {
        buf[*n < len ? *n : len - 1u] = '\0';
    }
}

void fw_format_real(real_t v, char *buf, size_t len)
{
    /* Fixed point, six decimals at most, trailing zeros dropped: the tables'
     * numbers run from 1e-6 to 1e5, well inside what this shows. */
    char tmp[24];
    size_t n = 0;
    if (v < R(0.0f)) {
        tmp[n++] = '-';
        v = -v;
    }
    if (!(v < R(4e9f))) {
        v = R(4e9f);    /* NaN and what uint32 cannot hold: the tables hold neither */
    }
    uint32_t whole = (uint32_t)v;
    uint32_t frac = (uint32_t)((v - (real_t)whole) * R(1e6f) + R(0.5f));
    if (frac >= 1000000u) {
        ++whole;
        frac -= 1000000u;
    }
    char digits[10];
    int d = 0;
    do {
        digits[d++] = (char)('0' + whole % 10u);
        whole /= 10u;
    } while (whole != 0u && d < 10);
    while (d > 0) {
        tmp[n++] = digits[--d];
    }
    if (frac != 0u) {
        tmp[n++] = '.';
        for (uint32_t scale = 100000u; frac != 0u; scale /= 10u) {
            tmp[n++] = (char)('0' + frac / scale);
            frac %= scale;
        }
    }
    tmp[n] = '\0';
    size_t i = 0;
    for (; len > 0u && i + 1u < len && tmp[i]; ++i) {
        buf[i] = tmp[i];
    }
    if (len > 0u) {
        buf[i] = '\0';
    }
}

void fw_param_range(const fw_param_t *p, char *buf, size_t len)
{
    size_t n = 0;
    char lo[16], hi[16];
    fw_format_real((real_t)p->lo, lo, sizeof(lo));
    fw_format_real((real_t)p->hi, hi, sizeof(hi));
    append(buf, len, &n, fw_param_integer(p) ? "an integer " : "");
    append(buf, len, &n, lo);
    append(buf, len, &n, "..");
    append(buf, len, &n, hi);
    if (p->unit[0]) {
        append(buf, len, &n, " ");
        append(buf, len, &n, p->unit);
    }
}

/* The fewest digits that read back as the same float. */
static void shortest(float v, char *buf, size_t len)
{
    for (int digits = 6; digits <= 9; ++digits) {
        snprintf(buf, len, "%.*g", digits, (double)v);
        if (strtof(buf, NULL) == v) {
            return;
        }
    }
}

int fw_param_format_json(const fw_param_t *p, const fw_config_t *defaults, char *buf, size_t len)
{
    char name[FW_PARAM_NAME_MAX], lo[24], hi[24], def[24];
    fw_param_name(p, name, sizeof(name));
    shortest(p->lo, lo, sizeof(lo));
    shortest(p->hi, hi, sizeof(hi));
    shortest((float)fw_param_get(defaults, p), def, sizeof(def));
    return snprintf(buf, len,
                    "{\"name\": \"%s\", \"unit\": \"%s\", \"min\": %s, \"max\": %s, \"integer\": %s, "
                    "\"default\": %s, \"settable\": %s}",
                    name, p->unit, lo, hi, fw_param_integer(p) ? "true" : "false", def,
                    fw_param_settable(p) ? "true" : "false");
}

/* snprintf at buf + *n, however far *n has run past len. */
#define AT_END(buf, len, n) ((n) < (len) ? (buf) + (n) : NULL), ((n) < (len) ? (len) - (n) : 0u)

int fw_params_format_changed(const fw_config_t *cfg, const fw_config_t *defaults, char *buf, size_t len)
{
    size_t n = (size_t)snprintf(buf, len, "\"params\": {");
    const char *sep = "";
    fw_param_t p;
    for (size_t i = 0; fw_param_at(i, &p); ++i) {
        const real_t v = fw_param_get(cfg, &p);
        if (!fw_param_settable(&p) || v == fw_param_get(defaults, &p)) {
            continue;
        }
        char name[FW_PARAM_NAME_MAX], value[24];
        fw_param_name(&p, name, sizeof(name));
        shortest((float)v, value, sizeof(value));
        n += (size_t)snprintf(AT_END(buf, len, n), "%s\"%s\": %s", sep, name, value);
        sep = ", ";
    }
    n += (size_t)snprintf(AT_END(buf, len, n), "}");
    return (int)n;
}
