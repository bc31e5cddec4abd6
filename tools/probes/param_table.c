/* param-table: the parameter tables as Markdown, for make params.
 *
 * Each module's table (an X-macro in its header: field, default, unit,
 * range, reason) is the one home of its numbers; this prints them, with
 * the defaults as the module's own *_params_default sets them, so that the
 * document cannot drift from the code.
 *
 * exit codes: 0 printed, 2 bad arguments.
 */
#include <stdio.h>
#include <string.h>

#include "dcm.h"
#include "estimator.h"
#include "fw_app.h"
#include "gait.h"
#include "stand_ctrl.h"
#include "step_adjust.h"
#include "walk_ctrl.h"
#include "zmp.h"
#include "zmp_comp.h"

static void header(const char *module, const char *type, const char *file)
{
    printf("\n## `%s` (`%s`, %s)\n\n", module, type, file);
    printf("| parameter | default | unit | range | why |\n|---|---|---|---|---|\n");
}

static void real_row(const char *field, double value, const char *note, const char *unit, double lo, double hi,
                     const char *why)
{
    printf("| `%s` | %.6g%s | %s | %.6g .. %.6g | %s |\n", field, value, note, unit, lo, hi, why);
}

static void int_row(const char *field, int value, const char *unit, int lo, int hi, const char *why)
{
    printf("| `%s` | %d | %s | %d .. %d | %s |\n", field, value, unit, lo, hi, why);
}

/* Row printers over a table's rows; each reads the defaults from a local p. */
#define ROW_R(field, def, unit, lo, hi, why) real_row(#field, (double)p.field, "", unit, (double)(lo), (double)(hi), why);
#define ROW_I(field, def, unit, lo, hi, why) int_row(#field, (int)p.field, unit, (int)(lo), (int)(hi), why);
#define ROW_D(field, unit, lo, hi, why) \
    real_row(#field, (double)p.field, " (derived)", unit, (double)(lo), (double)(hi), why);
#define ROW_P(field, def, unit, why) printf("| `%s` | %.6g | %s | (placed) | %s |\n", #field, (double)p.field, unit, why);
#define ROW_Q(field, def, unit, lo, hi, why) \
    real_row(#field, (double)qr_to_real(p.field), "", unit, (double)(lo), (double)(hi), why);
#define ROW_QD(field, unit, lo, hi, why) \
    real_row(#field, (double)qr_to_real(p.field), " (derived)", unit, (double)(lo), (double)(hi), why);
#define ROW_T(field, def, unit, lo, hi, why) \
    real_row(#field, (double)qr_dt_to_real(p.field), "", unit, (double)(lo), (double)(hi), why);

static void tables_of_the_gait(void)
{
    {
        gait_params_t p;
        gait_params_default(&p);
        header("gait", "gait_params_t", "firmware/core/gait.h");
        GAIT_PARAM_TABLE(ROW_R, ROW_I, ROW_D, ROW_P)
    }
    {
        gait_contact_params_t p;
        gait_contact_default(&p);
        header("gait_contact", "gait_contact_params_t", "firmware/core/gait.h");
        GAIT_CONTACT_PARAM_TABLE(ROW_R, ROW_I)
    }
}

static void tables_of_the_estimate(void)
{
    {
        est_params_t p;
        est_params_default(&p);
        header("estimator", "est_params_t", "firmware/core/estimator.h");
        EST_PARAM_TABLE(ROW_R, ROW_I)
    }
    {
        zmp_params_t p;
        robot_model_t m;
        robot_model_default(&m);
        zmp_params_default(&p, &m);
        header("zmp", "zmp_params_t", "firmware/core/zmp.h");
        ZMP_PARAM_TABLE(ROW_R, ROW_D)
    }
}

static void tables_of_the_control(void)
{
    {
        stand_params_t p;
        stand_params_default(&p);
        header("stand_ctrl", "stand_params_t", "firmware/core/stand_ctrl.h");
        STAND_PARAM_TABLE(ROW_R, ROW_I)
    }
    {
        walk_params_t p;
        walk_params_default(&p);
        header("walk_ctrl", "walk_params_t", "firmware/core/walk_ctrl.h");
        WALK_PARAM_TABLE(ROW_R, ROW_I)
    }
    {
        dcm_params_t p;
        dcm_params_default(&p);
        header("dcm", "dcm_params_t", "firmware/core/dcm.h");
        DCM_PARAM_TABLE(ROW_R, ROW_I)
    }
    {
        sa_params_t p;
        sa_params_default(&p);
        header("step_adjust", "sa_params_t", "firmware/core/step_adjust.h");
        SA_PARAM_TABLE(ROW_R, ROW_I)
    }
    {
        st_params_t p;
        st_params_default(&p);
        header("step_timing", "st_params_t", "firmware/core/step_timing.h");
        ST_PARAM_TABLE(ROW_R, ROW_I)
    }
    {
        zc_params_t p;
        robot_model_t m;
        robot_model_default(&m);
        zc_params_default(&p, &m);
        header("zmp_comp", "zc_params_t", "firmware/core/zmp_comp.h");
        ZC_PARAM_TABLE(ROW_Q, ROW_Q, ROW_T, ROW_I, ROW_QD, ROW_QD)
    }
}

#define ROW_U(field, def, unit, lo, hi, why) \
    printf("| `%s` | %u | %s | %u .. %u | %s |\n", #field, (unsigned)p.field, unit, (unsigned)(lo), (unsigned)(hi), why);
#define SETTING_R(field, value, unit, why) printf("| `%s` | %.6g | %s | %s |\n", #field, (double)p.field, unit, why);
#define SETTING_I(field, value, unit, why) printf("| `%s` | %d | %s | %s |\n", #field, (int)p.field, unit, why);

static void tables_of_the_node(void)
{
    fw_config_t p;
    fw_config_default(&p);
    header("fw_app", "fw_config_t", "firmware/app/fw_app.h");
    FW_CONFIG_TABLE(ROW_R, ROW_U, ROW_I)
    printf("\n## The node's settings of the core (`FW_CORE_SETTINGS`, firmware/app/fw_app.h)\n\n"
           "Where the node departs from a module's default above; each lies in its row's range.\n\n"
           "| parameter | value | unit | why |\n|---|---|---|---|\n");
    FW_CORE_SETTINGS(SETTING_R, SETTING_I)
}

int main(int argc, char **argv)
{
    if (argc > 1) {
        const int help = strcmp(argv[1], "--help") == 0;
        fprintf(help ? stdout : stderr,
                "usage: param-table\nThe core's parameter tables (field, default, unit, range, reason) as "
                "Markdown on stdout.\nexit codes: 0 printed, 2 bad arguments\n");
        return help ? 0 : 2;
    }
    printf("# The controller's parameters\n\n"
           "Generated by `make params` from the parameter tables in the headers: each number's one "
           "home. A configuration outside a range is clamped to it by the module's `*_params_clamp`.\n");
    tables_of_the_gait();
    tables_of_the_estimate();
    tables_of_the_control();
    tables_of_the_node();
    return 0;
}
