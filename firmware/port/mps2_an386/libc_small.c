/* The C library's string compares, small: newlib's are unrolled for a
 * speed the node never needs (it compares names at start only), in flash
 * it cannot spare. The linker takes these before the library's. */
#include <stddef.h>
#include <string.h>

int strcmp(const char *a, const char *b)
{
    while (*a != '\0' && *a == *b) {
        ++a;
        ++b;
    }
    return (int)(unsigned char)*a - (int)(unsigned char)*b;
}

int strncmp(const char *a, const char *b, size_t n)
{
    for (; n > 0; --n, ++a, ++b) {
        if (*a != *b || *a == '\0') {
            return (int)(unsigned char)*a - (int)(unsigned char)*b;
        }
    }
    return 0;
}
