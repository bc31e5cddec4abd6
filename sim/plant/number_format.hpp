// truth.csv's number format, fast: exactly what printf("%.9g") prints.
//
// printf spends most of a truth.csv row. Values between 1e-6 and 1e9 in
// magnitude (nearly all of a row) are rounded to nine significant digits by
// exact integer arithmetic on the double's mantissa (correct rounding, ties
// to even, as glibc's printf); the rest go through std::to_chars, which the
// standard defines as printf's %.*g. tests/test_truth_format.py holds it to
// Python's "%.9g" over random, tie and power-of-ten values.
#pragma once

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>

namespace plant {

// printf("%.9g", v) into p for 1e-6 <= |v| < 1e9, by exact integer
// arithmetic; nullptr elsewhere.
inline char* format_g9_fast(char* p, double v) {
    const double a = std::fabs(v);
    if (!(a >= 1e-6 && a < 1e9)) return nullptr;
    uint64_t bits;
    std::memcpy(&bits, &a, sizeof bits);
    const uint64_t m = (bits & ((uint64_t{1} << 52) - 1)) | (uint64_t{1} << 52);
    const int s = 1075 - static_cast<int>(bits >> 52);   // a = m / 2^s, s in [23, 73] here
    static const double kDec[] = {1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8};
    static const uint64_t kPow[] = {1ull, 10ull, 100ull, 1000ull, 10000ull, 100000ull, 1000000ull, 10000000ull,
                                    100000000ull, 1000000000ull, 10000000000ull, 100000000000ull,
                                    1000000000000ull, 10000000000000ull, 100000000000000ull,
                                    1000000000000000ull};
    int E = -6;
    while (E < 8 && a >= kDec[E + 6]) ++E;   // an estimate: the exact test follows
    using u128 = unsigned __int128;
    uint64_t q = 0;
    for (int tries = 0; tries < 3 && q == 0; ++tries) {
        const int k = 8 - E;
        if (k < 0 || k > 15) return nullptr;
        const u128 n = static_cast<u128>(m) * kPow[k];   // a·10^k = n / 2^s
        const uint64_t fl = static_cast<uint64_t>(n >> s);
        if (fl < 100000000u) { --E; continue; }
        if (fl >= 1000000000u) { ++E; continue; }
        const u128 r = n - (static_cast<u128>(fl) << s), half = static_cast<u128>(1) << (s - 1);
        q = fl + ((r > half || (r == half && (fl & 1))) ? 1 : 0);
        if (q == 1000000000u) { q = 100000000u; ++E; }
    }
    if (q == 0) return nullptr;
    char d[9];
    for (int i = 8; i >= 0; --i) { d[i] = static_cast<char>('0' + q % 10); q /= 10; }
    int last = 8;                                  // the last significant digit
    while (last > 0 && d[last] == '0') --last;
    if (v < 0) *p++ = '-';
    if (E < -4 || E >= 9) {
        *p++ = d[0];
        if (last > 0) { *p++ = '.'; std::memcpy(p, d + 1, static_cast<size_t>(last)); p += last; }
        *p++ = 'e';
        *p++ = E < 0 ? '-' : '+';
        const int ae = E < 0 ? -E : E;
        *p++ = static_cast<char>('0' + ae / 10);
        *p++ = static_cast<char>('0' + ae % 10);
    } else if (E >= 0) {
        std::memcpy(p, d, static_cast<size_t>(E + 1)); p += E + 1;
        if (last > E) { *p++ = '.'; std::memcpy(p, d + E + 1, static_cast<size_t>(last - E)); p += last - E; }
    } else {
        *p++ = '0'; *p++ = '.';
        for (int i = 0; i < -E - 1; ++i) *p++ = '0';
        std::memcpy(p, d, static_cast<size_t>(last + 1)); p += last + 1;
    }
    return p;
}

// Appends v exactly as printf("%.9g", v) (NaN aside: callers spell it).
inline void append_g9(std::string& out, double v) {
    char buf[32];
    char* end;
    if (v == 0.0) { buf[0] = '0'; end = buf + 1; }
    else if (!(end = format_g9_fast(buf, v))) end = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 9).ptr;
    out.append(buf, end);
}

}  // namespace plant
