/* --key FILE (key_file.h). */
#define _POSIX_C_SOURCE 200809L
#include "key_file.h"

#include "fw_options.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int key_file_read(const char *path, uint8_t key[FW_KEY_LEN], char *err, size_t err_len)
{
    const int fd = open(path, O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
    if (fd < 0) {
        snprintf(err, err_len, "--key %s: cannot open it: %s; fix: 'biped-hil keygen %s' writes a new key",
                 path, strerror(errno), path);
        return -1;
    }
    struct stat st;
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        snprintf(err, err_len, "--key %s: not a regular file", path);
        close(fd);
        return -1;
    }
    /* Anyone else able to read the key can forge commands. */
    if ((st.st_mode & 0777) != 0600) {
        snprintf(err, err_len, "--key %s: mode %04o refused, the key must be its owner's alone; fix: chmod 600 %s",
                 path, (unsigned)(st.st_mode & 0777), path);
        close(fd);
        return -1;
    }
    char text[2 * FW_KEY_LEN + 3];
    const ssize_t n = read(fd, text, sizeof(text));
    close(fd);
    const int ok = fw_options_key_hex(text, n > 0 ? (size_t)n : 0u, key);
    memset(text, 0, sizeof(text));
    if (!ok) {
        snprintf(err, err_len, "--key %s: not a key (32 hex digits and an optional newline); fix: "
                 "'biped-hil keygen %s'", path, path);
        return -1;
    }
    return 0;
}
