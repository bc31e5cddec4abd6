// The session's record of the bus: every frame the plant receives and every
// frame it sends, in the order it handles them, in candump -L format.
//
// The plant writes it because the lockstep waits for the plant: a frame the
// plant handled is in the record, so the record cannot lose one the way an
// observer on the bus can (candump, --candump, still can). Time stamps are
// simulated time, cycle k at k ms and frames 1 us apart within a cycle, so
// the same session gives the same bytes over SocketCAN and in-process.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>

#include "devices/frame.hpp"

namespace devices {

class BusLog {
public:
    BusLog() = default;
    // Throws std::runtime_error if the file cannot be written.
    BusLog(const std::string& path, const std::string& iface);
    ~BusLog();
    BusLog(const BusLog&) = delete;
    BusLog& operator=(const BusLog&) = delete;

    bool open() const { return f_ != nullptr; }
    // Starts cycle k's stamps; the next frame is stamped k ms.
    void start_cycle(long long k);
    void log(const Frame& f);
    void flush() const;

private:
    std::FILE* f_ = nullptr;
    std::string iface_;
    long long cycle_ = 0;
    long long slot_ = 0;
};

}  // namespace devices
