/* The node's FW_CMD key from a file (--key FILE): 32 hex digits, an
 * optional newline, nothing else, in a regular file of mode 0600. */
#ifndef BIPED_PORT_KEY_FILE_H
#define BIPED_PORT_KEY_FILE_H

#include <stddef.h>
#include <stdint.h>

#include "fw_app.h"

#ifdef __cplusplus
extern "C" {
#endif

/* 0 and the key in key; -1 with the reason and its fix in err (the key's
 * bytes never appear in it). */
int key_file_read(const char *path, uint8_t key[FW_KEY_LEN], char *err, size_t err_len);

#ifdef __cplusplus
}
#endif

#endif /* BIPED_PORT_KEY_FILE_H */
