/* codec-check: the generated C codec behind a line protocol, so that pytest
 * can compare it with cantools byte for byte.
 *
 *   E <id-hex> <v0> <v1> ...   -> hex payload of the packed frame
 *   D <id-hex> <payload-hex>   -> the decoded physical values, %.17g
 *   C <id-hex> <payload-hex>   -> the E2E CRC-8 of that payload
 * Unknown IDs and malformed lines answer "ERR <reason>".
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "codec_table.h"
#include "e2e.h"

static const codec_entry_t *find(unsigned long id)
{
    for (size_t i = 0; i < codec_table_len; ++i) {
        if (codec_table[i].id == id) {
            return &codec_table[i];
        }
    }
    return NULL;
}

static int parse_hex(const char *text, uint8_t *out, size_t max)
{
    size_t n = strlen(text);
    if (n % 2 != 0 || n / 2 > max) {
        return -1;
    }
    for (size_t i = 0; i < n / 2; ++i) {
        unsigned byte;
        if (sscanf(text + 2 * i, "%2x", &byte) != 1) {
            return -1;
        }
        out[i] = (uint8_t)byte;
    }
    return (int)(n / 2);
}

int main(void)
{
    char line[4096];
    while (fgets(line, sizeof(line), stdin)) {
        char *save = NULL;
        char *op = strtok_r(line, " \t\n", &save);
        char *id_text = strtok_r(NULL, " \t\n", &save);
        if (!op || !id_text) {
            puts("ERR syntax");
            fflush(stdout);
            continue;
        }
        const codec_entry_t *e = find(strtoul(id_text, NULL, 16));
        uint8_t buf[64];
        if (!e) {
            puts("ERR unknown id");
        } else if (op[0] == 'E') {
            double v[64];
            size_t n = 0;
            char *tok;
            while (n < 64 && (tok = strtok_r(NULL, " \t\n", &save)) != NULL) {
                v[n++] = strtod(tok, NULL);
            }
            if (n != e->num_signals) {
                puts("ERR signal count");
            } else {
                int len = e->encode(v, buf, sizeof(buf));
                for (int i = 0; i < len; ++i) {
                    printf("%02X", buf[i]);
                }
                putchar('\n');
            }
        } else if (op[0] == 'D' || op[0] == 'C') {
            char *hex = strtok_r(NULL, " \t\n", &save);
            int len = hex ? parse_hex(hex, buf, sizeof(buf)) : -1;
            if (len < 0) {
                puts("ERR payload");
            } else if (op[0] == 'C') {
                printf("%02X\n", e2e_crc8(e->id, buf, (size_t)len));
            } else {
                double v[64];
                if (e->decode(buf, (size_t)len, v) < 0) {
                    puts("ERR length");
                } else {
                    for (int i = 0; i < e->num_signals; ++i) {
                        printf(i ? " %.17g" : "%.17g", v[i]);
                    }
                    putchar('\n');
                }
            }
        } else {
            puts("ERR op");
        }
        fflush(stdout);
    }
    return 0;
}
