// format-check: truth.csv's number format behind a line protocol, for
// tests/test_truth_format.py. Each input line is a double's 64 bits in hex;
// each output line is that double as truth.csv writes it.
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <string>

#include "plant/number_format.hpp"

int main() {
    char line[64];
    std::string out;
    while (std::fgets(line, sizeof line, stdin)) {
        uint64_t bits = 0;
        if (std::sscanf(line, "%" SCNx64, &bits) != 1) {
            std::fprintf(stderr, "format-check: not a hex double: %s", line);
            return 2;
        }
        double v;
        std::memcpy(&v, &bits, sizeof v);
        out.clear();
        plant::append_g9(out, v);
        out += '\n';
        std::fputs(out.c_str(), stdout);
    }
    return 0;
}
