// Bus personalities of the robot's devices, played by the plant: two 3-axis
// leg drives, two foot F/T sensors and the base IMU (docs/protocol.md).
//
// On SYNC(k) the drives apply the torques commanded in cycle k-1, the plant
// integrates one control period, and every device answers with its
// feedback tagged k. A repeated SYNC(k) is answered with the same feedback
// and no integration, which is what lets the controller use SYNC(0) as a
// boot handshake without breaking lockstep.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <vector>

#include "devices/frame.hpp"
#include "devices/sensor_noise.hpp"
#include "plant/plant.hpp"

namespace devices {

struct Counters {
    uint32_t rx_ignored = 0;      // IDs no device consumes (controller status, ...)
    uint32_t rx_bad_len = 0;
    uint32_t rx_bad_crc = 0;
    uint32_t rx_out_of_range = 0;
    uint32_t rx_stale = 0;        // command counter not of the previous cycle
    uint32_t cmd_missing = 0;     // a drive reached SYNC without a fresh command
    uint32_t drive_timeouts = 0;  // cycles a drive spent in its own zero-torque fallback
    uint32_t sync_repeats = 0;
};

class RobotDevices {
public:
    // A drive keeps its last torque for this many SYNCs without a fresh
    // command, then falls back to zero torque (a drive's own watchdog).
    static constexpr uint32_t kDriveHoldCycles = 3;

    explicit RobotDevices(plant::Plant& plant);

    // Handles one received frame; appends the frames to transmit to `out`.
    // Returns true when the frame made the plant step one period.
    bool on_frame(const Frame& frame, std::vector<Frame>& out);

    // No SYNC for the idle timeout: the controller is gone. In lockstep time
    // stops with the SYNC, but in the wall time that passed each drive's own
    // watchdog (kDriveHoldCycles) has expired, so each cuts its torque.
    void on_bus_silent();
    // The torque each joint's drive applies now, hip/knee/ankle left then right.
    std::array<double, 6> applied_torques_nm() const;

    const Counters& counters() const { return counters_; }
    bool has_cycle() const { return has_cycle_; }
    uint32_t last_cycle() const { return last_cycle_; }

private:
    struct Drive {
        std::array<double, 3> tau_cmd_nm{};   // latest accepted command
        bool fresh = false;                   // accepted since the last SYNC
        uint8_t counter = 0;
        uint32_t missed_in_row = 0;
        std::array<double, 3> tau_applied_nm{};
    };

    void on_sync(uint32_t cycle, std::vector<Frame>& out);
    void on_leg_cmd(int leg, const Frame& frame);
    void apply_drive(Drive& d, bool first_cycle);
    // One cycle's readings of every sensor, noise included.
    struct Measurement {
        std::array<double, plant::kNumJoints> q_rad{}, qd_rad_s{}, tau_nm{};
        std::array<plant::FootWrench, 2> wrench{};
        plant::ImuSample imu{};
    };
    Measurement measure();
    const Measurement& delayed(const Measurement& now);
    void encode_feedback(uint32_t cycle);
    void encode_legs(uint8_t counter, const Measurement& m);
    void encode_feet(uint8_t counter, const Measurement& m);
    void encode_imu(uint8_t counter, const plant::ImuSample& s);

    plant::Plant& plant_;
    SensorNoise noise_;
    Counters counters_;
    std::array<Drive, 2> drives_;
    bool has_cycle_ = false;
    uint32_t last_cycle_ = 0;
    std::vector<Frame> last_feedback_;
    std::deque<Measurement> history_;   // the newest last: the sensors' latency line
};

}  // namespace devices
