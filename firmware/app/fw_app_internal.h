/* What the node's rooms share among themselves (fw_config.c, fw_rx.c,
 * fw_state.c, fw_cycle.c, fw_tx.c); the ports see fw_app.h only. */
#ifndef BIPED_APP_FW_APP_INTERNAL_H
#define BIPED_APP_FW_APP_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "fw_app.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A diagnostic counter, saturating. */
static inline void fw_count(uint16_t *counter)
{
    if (*counter < UINT16_MAX) {
        ++*counter;
    }
}

/* fw_config.c */
void fw_config_clamp(fw_config_t *cfg);
/* The core modules' tables within their ranges: their step functions take
 * them so, clamped here once, at start and after anything sets a row, never
 * in every cycle (docs/firmware.md, "What keeps the cycle cheap"). */
void fw_config_hold_modules(fw_config_t *cfg);

/* fw_state.c */
void fw_state_enter_safe(fw_app_t *app, uint16_t fault);
void fw_state_command(fw_app_t *app, unsigned command);
void fw_state_watchdog(fw_app_t *app);
int fw_state_all_devices_seen(const fw_app_t *app);
void fw_state_advance_to_walk(fw_app_t *app);
/* PARAM_SET's row `index` to v, in STANDBY only; a GET's answer; a
 * refusal (counted). Each leaves this cycle's answer (fw_param_reply_t). */
void fw_state_param_set(fw_app_t *app, uint16_t index, real_t v);
void fw_state_param_refused(fw_app_t *app, uint16_t index, uint8_t status);
void fw_state_param_reply(fw_app_t *app, uint16_t index, uint8_t status);

/* fw_tx.c */
size_t fw_tx_commands(const fw_app_t *app, bus_frame_t *out);
void fw_tx_status(const fw_app_t *app, bus_frame_t *out);
void fw_tx_param_value(const fw_app_t *app, bus_frame_t *out);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_APP_FW_APP_INTERNAL_H */
