/* The node's set-up: fw_config_t's defaults from every module's table and
 * the node's own (FW_CONFIG_TABLE, FW_CORE_SETTINGS), the foot applied to
 * every module that models it, and the ranges held. */
#include "fw_app.h"
#include "fw_app_internal.h"

#include "core_util.h"

void fw_config_default(fw_config_t *cfg)
{
    {
        fw_config_t *const p = cfg;   /* the name the table's default rows write through */
        FW_CONFIG_TABLE(CU_DEFAULT_R, CU_DEFAULT_I, CU_DEFAULT_I)
    }
    cfg->dt_s = R(CU_PERIOD_S);
    stand_params_default(&cfg->stand);
    gait_params_default(&cfg->gait);
    gait_contact_default(&cfg->contact);
    walk_params_default(&cfg->walk);
    sa_params_default(&cfg->step_adjust);
    est_params_default(&cfg->est);
#define FW_SETTING_R(field, value, unit, why) cfg->field = R(value);
#define FW_SETTING_I(field, value, unit, why) cfg->field = (value);
    FW_CORE_SETTINGS(FW_SETTING_R, FW_SETTING_I)
#undef FW_SETTING_R
#undef FW_SETTING_I
    cfg->est.dt_s = cfg->dt_s;
    zmp_params_default(&cfg->zmp, &cfg->walk.model);
    zc_params_default(&cfg->comp, &cfg->walk.model);
    cfg->comp.dt_s = qr_dt_from_real(cfg->dt_s);
    fw_config_apply_foot(cfg);
}

void fw_config_apply_foot(fw_config_t *cfg)
{
    const fw_foot_t f = cfg->foot;
    robot_model_set_sole(&cfg->walk.model, f.heel_m, f.toe_m);
    robot_model_set_sole(&cfg->stand.model, f.heel_m, f.toe_m);
    robot_model_set_sole(&cfg->est.model, f.heel_m, f.toe_m);
    cfg->zmp.sole_heel_m = f.heel_m;
    cfg->zmp.sole_toe_m = f.toe_m;
    cfg->comp.boundary_m = qr_from_real(f.boundary_m);
}

#define CU_PARAMS_T fw_config_t
static const cu_real_range_t fw_real_ranges[] = {FW_CONFIG_TABLE(CU_RANGE_R, CU_NO_ROW, CU_NO_ROW)};
static const cu_int_range_t fw_int_ranges[] = {FW_CONFIG_TABLE(CU_NO_ROW, CU_NO_ROW, CU_RANGE_I)};
#undef CU_PARAMS_T

static uint32_t clamp_u32(uint32_t x, uint32_t lo, uint32_t hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

/* The node's settings within their table's ranges. */
void fw_config_clamp(fw_config_t *cfg)
{
    (void)cu_clamp_ranges(cfg, fw_real_ranges, CU_COUNT(fw_real_ranges), fw_int_ranges, CU_COUNT(fw_int_ranges), 1u);
#define FW_CLAMP_U(field, def, unit, lo, hi, why) cfg->field = clamp_u32(cfg->field, lo, hi);
    FW_CONFIG_TABLE(CU_NO_ROW, FW_CLAMP_U, CU_NO_ROW)
#undef FW_CLAMP_U
    fw_config_hold_modules(cfg);
}

void fw_config_hold_modules(fw_config_t *cfg)
{
    (void)stand_params_clamp(&cfg->stand);
    (void)gait_contact_params_clamp(&cfg->contact);
    (void)dcm_params_clamp(&cfg->walk.dcm);
    (void)sa_params_clamp(&cfg->step_adjust);
    (void)est_params_clamp(&cfg->est);
    (void)zmp_params_clamp(&cfg->zmp);
    (void)zc_params_clamp(&cfg->comp);
}

int fw_foot_rule(const fw_foot_t *f)
{
    const real_t len = f->heel_m + f->toe_m;
    if (len < FW_FOOT_LEN_MIN_M || len > FW_FOOT_LEN_MAX_M) {
        return FW_FOOT_BAD_LENGTH;
    }
    return f->boundary_m > f->toe_m - FW_FOOT_BOUNDARY_INSET_M ? FW_FOOT_BAD_BOUNDARY : FW_FOOT_OK;
}
