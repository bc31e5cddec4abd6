#include "devices/bus_log.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace devices {

namespace {

// v in decimal, zero-padded to at least `width` digits.
char* decimal(char* p, long long v, int width) {
    char digits[24];
    int n = 0;
    do {
        digits[n++] = static_cast<char>('0' + v % 10);
        v /= 10;
    } while (v > 0);
    while (n < width) digits[n++] = '0';
    while (n > 0) *p++ = digits[--n];
    return p;
}

}  // namespace

BusLog::BusLog(const std::string& path, const std::string& iface) : iface_(iface) {
    if (path.empty()) return;
    f_ = std::fopen(path.c_str(), "w");
    if (!f_) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
}

BusLog::~BusLog() {
    if (f_) std::fclose(f_);
}

void BusLog::start_cycle(long long k) {
    cycle_ = k;
    slot_ = 0;
}

void BusLog::flush() const {
    if (f_) std::fflush(f_);
}

// "(s.us) IFACE ID##1DATA": candump -L for a CAN FD frame with BRS, ID as
// "%03X", data as upper-case hex; formatted by hand because printf cost
// more than the controller.
void BusLog::log(const Frame& f) {
    if (!f_) return;
    static const char kHex[] = "0123456789ABCDEF";
    const long long us = cycle_ * 1000 + (slot_++);
    char line[64 + 2 * sizeof f.data];
    char* p = line;
    *p++ = '(';
    p = decimal(p, us / 1000000, 1);
    *p++ = '.';
    p = decimal(p, us % 1000000, 6);
    *p++ = ')';
    *p++ = ' ';
    for (size_t i = 0; i < iface_.size() && i < 16; ++i) *p++ = iface_[i];
    *p++ = ' ';
    int id_digits = 3;
    while (id_digits < 8 && (f.id >> (4 * id_digits)) != 0) ++id_digits;
    for (int d = id_digits - 1; d >= 0; --d) *p++ = kHex[(f.id >> (4 * d)) & 0xF];
    for (const char* c = "##1"; *c; ++c) *p++ = *c;
    for (uint8_t i = 0; i < f.len && i < sizeof f.data; ++i) {
        *p++ = kHex[f.data[i] >> 4];
        *p++ = kHex[f.data[i] & 0xF];
    }
    *p++ = '\n';
    std::fwrite(line, 1, static_cast<size_t>(p - line), f_);
}

}  // namespace devices
