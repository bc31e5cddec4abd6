/* The bindings' ABI check (tests/bindings/__init__.py): each shim lists the
 * length of every flat array it reads or writes, by name, and exports
 * PREFIX_abi(name) over that list; the Python half compares its own
 * lengths with it at load (-1: a name the shim does not know). */
#ifndef BIPED_TESTS_SHIM_ABI_H
#define BIPED_TESTS_SHIM_ABI_H

#include <string.h>

typedef struct {
    const char *name;
    int len;
} shim_abi_t;

static inline int shim_abi_find(const shim_abi_t *t, size_t n, const char *name)
{
    for (size_t i = 0; i < n; ++i) {
        if (strcmp(t[i].name, name) == 0) {
            return t[i].len;
        }
    }
    return -1;
}

/* Defines int PREFIX_abi(const char *name) over the array TABLE. */
#define SHIM_ABI(prefix, table)                                           \
    int prefix##_abi(const char *name);                                   \
    int prefix##_abi(const char *name)                                    \
    {                                                                     \
        return shim_abi_find(table, sizeof(table) / sizeof(table[0]), name); \
    }

#endif /* BIPED_TESTS_SHIM_ABI_H */
