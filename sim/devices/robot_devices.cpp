#include "devices/robot_devices.hpp"

#include <algorithm>
#include <cstring>

extern "C" {
#include "biped.h"         // generated from protocol/biped.dbc
#include "biped_limits.h"  // generated [min|max] of every signal
#include "e2e.h"
}

namespace devices {

namespace {

// A real sensor saturates at its range; the frame then carries the limit.
// NaN never leaves the plant as a number: it would be undefined behaviour in
// the codec's float-to-integer conversion.
double sat(double v, double lo, double hi) {
    if (v != v) return 0.0;
    return std::min(std::max(v, lo), hi);
}

#define SAT(msg, sig, v) sat((v), BIPED_##msg##_##sig##_MIN, BIPED_##msg##_##sig##_MAX)

template <typename PackFn, typename Msg>
Frame seal(uint32_t id, PackFn pack, const Msg& m) {
    Frame f;
    f.id = id;
    f.len = static_cast<uint8_t>(pack(f.data, &m, sizeof(f.data)));
    e2e_seal(f.id, f.data, f.len);
    return f;
}

}  // namespace

RobotDevices::RobotDevices(plant::Plant& plant) : plant_(plant), noise_(plant.config().noise) {}

bool RobotDevices::on_frame(const Frame& frame, std::vector<Frame>& out) {
    struct Route { uint32_t id; uint8_t len; };
    static const Route routes[] = {
        {BIPED_SYNC_FRAME_ID, BIPED_SYNC_LENGTH},
        {BIPED_LEG_CMD_L_FRAME_ID, BIPED_LEG_CMD_L_LENGTH},
        {BIPED_LEG_CMD_R_FRAME_ID, BIPED_LEG_CMD_R_LENGTH},
    };
    const Route* route = nullptr;
    for (const Route& r : routes) {
        if (r.id == frame.id) route = &r;
    }
    if (!route) {
        ++counters_.rx_ignored;
        return false;
    }
    if (frame.len != route->len) {
        ++counters_.rx_bad_len;
        return false;
    }
    if (!e2e_check(frame.id, frame.data, frame.len)) {
        ++counters_.rx_bad_crc;
        return false;
    }
    if (frame.id == BIPED_SYNC_FRAME_ID) {
        biped_sync_t m;
        biped_sync_unpack(&m, frame.data, frame.len);
        if (has_cycle_ && m.sync_cycle == last_cycle_) {
            ++counters_.sync_repeats;
            out.insert(out.end(), last_feedback_.begin(), last_feedback_.end());
            return false;
        }
        on_sync(m.sync_cycle, out);
        return true;
    }
    on_leg_cmd(frame.id == BIPED_LEG_CMD_L_FRAME_ID ? 0 : 1, frame);
    return false;
}

void RobotDevices::on_leg_cmd(int leg, const Frame& frame) {
    std::array<int16_t, 3> raw{};
    uint8_t counter = 0;
    if (leg == 0) {
        biped_leg_cmd_l_t m;
        biped_leg_cmd_l_unpack(&m, frame.data, frame.len);
        raw = {m.tau_cmd_hip_l, m.tau_cmd_knee_l, m.tau_cmd_ankle_l};
        counter = m.cmd_l_counter;
    } else {
        biped_leg_cmd_r_t m;
        biped_leg_cmd_r_unpack(&m, frame.data, frame.len);
        raw = {m.tau_cmd_hip_r, m.tau_cmd_knee_r, m.tau_cmd_ankle_r};
        counter = m.cmd_r_counter;
    }
    // Both legs share one scale and range (the DBC says so); the left
    // codec functions serve both.
    for (int16_t r : raw) {
        if (!biped_leg_cmd_l_tau_cmd_hip_l_is_in_range(r)) {
            ++counters_.rx_out_of_range;
            return;
        }
    }
    Drive& d = drives_[leg];
    if (!has_cycle_ || d.fresh || counter != static_cast<uint8_t>(last_cycle_ & 0xFFu)) {
        ++counters_.rx_stale;
        return;
    }
    for (int j = 0; j < 3; ++j) d.tau_cmd_nm[j] = biped_leg_cmd_l_tau_cmd_hip_l_decode(raw[j]);
    d.fresh = true;
    d.counter = counter;
}

void RobotDevices::apply_drive(Drive& d, bool first_cycle) {
    if (d.fresh) {
        d.missed_in_row = 0;
        d.tau_applied_nm = d.tau_cmd_nm;
    } else {
        if (!first_cycle) ++counters_.cmd_missing;
        ++d.missed_in_row;
        if (first_cycle || d.missed_in_row > kDriveHoldCycles) {
            if (!first_cycle) ++counters_.drive_timeouts;
            d.tau_applied_nm = {0.0, 0.0, 0.0};
        }
    }
    d.fresh = false;
}

void RobotDevices::on_bus_silent() {
    for (Drive& d : drives_) {
        if (d.tau_applied_nm != std::array<double, 3>{0.0, 0.0, 0.0}) ++counters_.drive_timeouts;
        d.tau_applied_nm = {0.0, 0.0, 0.0};
        d.fresh = false;
    }
    plant_.set_joint_torques({});
}

std::array<double, 6> RobotDevices::applied_torques_nm() const {
    std::array<double, 6> tau{};
    for (int leg = 0; leg < 2; ++leg)
        for (int j = 0; j < 3; ++j) tau[leg * 3 + j] = drives_[leg].tau_applied_nm[j];
    return tau;
}

void RobotDevices::on_sync(uint32_t cycle, std::vector<Frame>& out) {
    const bool first = !has_cycle_;
    std::array<double, plant::kNumJoints> tau{};
    for (int leg = 0; leg < 2; ++leg) {
        apply_drive(drives_[leg], first);
        for (int j = 0; j < 3; ++j) tau[leg * 3 + j] = drives_[leg].tau_applied_nm[j];
    }
    plant_.set_joint_torques(tau);
    plant_.step();
    has_cycle_ = true;
    last_cycle_ = cycle;
    encode_feedback(cycle);
    out.insert(out.end(), last_feedback_.begin(), last_feedback_.end());
}

RobotDevices::Measurement RobotDevices::measure() {
    // Truth through each sensor's noise model, in a fixed order so a seed
    // always draws the same numbers for the same channels.
    Measurement m;
    m.q_rad = plant_.joint_q_rad();
    m.qd_rad_s = plant_.joint_qd_rad_s();
    m.tau_nm = plant_.joint_tau_nm();
    for (size_t j = 0; j < m.q_rad.size(); ++j) {
        m.q_rad[j] = noise_.encoder(m.q_rad[j]);
        m.qd_rad_s[j] = noise_.velocity(m.qd_rad_s[j]);
        m.tau_nm[j] = noise_.torque(m.tau_nm[j]);
    }
    for (int side = 0; side < 2; ++side) {
        plant::FootWrench w = plant_.sensed_wrench(side);
        w.fx_n = noise_.force(w.fx_n);
        w.fz_n = noise_.force_z(w.fz_n);
        w.my_nm = noise_.moment(w.my_nm);
        m.wrench[side] = w;
    }
    m.imu = plant_.imu();
    m.imu.pitch_rad = noise_.pitch(m.imu.pitch_rad);
    m.imu.pitch_rate_rad_s = noise_.pitch_rate(m.imu.pitch_rate_rad_s);
    m.imu.ax_m_s2 = noise_.accel(m.imu.ax_m_s2);
    m.imu.az_m_s2 = noise_.accel(m.imu.az_m_s2);
    return m;
}

const RobotDevices::Measurement& RobotDevices::delayed(const Measurement& now) {
    // The sensors' latency: what they report under SYNC(k) was measured
    // delay cycles earlier; before that many cycles exist, the first one.
    history_.push_back(now);
    const size_t kept = static_cast<size_t>(std::max(0, plant_.config().sensor_delay_cycles)) + 1;
    while (history_.size() > kept) history_.pop_front();
    return history_.front();
}

void RobotDevices::encode_feedback(uint32_t cycle) {
    const Measurement& m = delayed(measure());
    const uint8_t counter = static_cast<uint8_t>(cycle & 0xFFu);
    last_feedback_.clear();
    encode_legs(counter, m);
    encode_feet(counter, m);
    encode_imu(counter, m.imu);
}

void RobotDevices::encode_legs(uint8_t counter, const Measurement& meas) {
    const auto& q = meas.q_rad;
    const auto& qd = meas.qd_rad_s;
    const auto& tau = meas.tau_nm;
    // The left and right frames differ only in names: one macro stamps both.
#define ENCODE_JOINT(side, SIDE, kind, KIND, joint, JOINT, value) \
    m.kind##_##joint##_##side =                                   \
        biped_leg_fb_##side##_##kind##_##joint##_##side##_encode(SAT(LEG_FB_##SIDE, KIND##_##JOINT##_##SIDE, value))
#define ENCODE_LEG_FB(side, SIDE, first)                                                 \
    {                                                                                    \
        biped_leg_fb_##side##_t m;                                                       \
        biped_leg_fb_##side##_init(&m);                                                  \
        m.fb_##side##_counter = counter;                                                 \
        ENCODE_JOINT(side, SIDE, q, Q, hip, HIP, q[first]);                              \
        ENCODE_JOINT(side, SIDE, q, Q, knee, KNEE, q[first + 1]);                        \
        ENCODE_JOINT(side, SIDE, q, Q, ankle, ANKLE, q[first + 2]);                      \
        ENCODE_JOINT(side, SIDE, qd, QD, hip, HIP, qd[first]);                           \
        ENCODE_JOINT(side, SIDE, qd, QD, knee, KNEE, qd[first + 1]);                     \
        ENCODE_JOINT(side, SIDE, qd, QD, ankle, ANKLE, qd[first + 2]);                   \
        ENCODE_JOINT(side, SIDE, tau, TAU, hip, HIP, tau[first]);                        \
        ENCODE_JOINT(side, SIDE, tau, TAU, knee, KNEE, tau[first + 1]);                  \
        ENCODE_JOINT(side, SIDE, tau, TAU, ankle, ANKLE, tau[first + 2]);                \
        last_feedback_.push_back(seal(BIPED_LEG_FB_##SIDE##_FRAME_ID, biped_leg_fb_##side##_pack, m)); \
    }
    ENCODE_LEG_FB(l, L, 0)
    ENCODE_LEG_FB(r, R, 3)
#undef ENCODE_LEG_FB
#undef ENCODE_JOINT
}

void RobotDevices::encode_feet(uint8_t counter, const Measurement& meas) {
#define ENCODE_FOOT_FT(side, SIDE, w)                                                    \
    {                                                                                    \
        biped_foot_ft_##side##_t m;                                                      \
        biped_foot_ft_##side##_init(&m);                                                 \
        m.ft_##side##_counter = counter;                                                 \
        m.fx_##side = biped_foot_ft_##side##_fx_##side##_encode(SAT(FOOT_FT_##SIDE, FX_##SIDE, w.fx_n)); \
        m.fz_##side = biped_foot_ft_##side##_fz_##side##_encode(SAT(FOOT_FT_##SIDE, FZ_##SIDE, w.fz_n)); \
        m.my_##side = biped_foot_ft_##side##_my_##side##_encode(SAT(FOOT_FT_##SIDE, MY_##SIDE, w.my_nm)); \
        last_feedback_.push_back(seal(BIPED_FOOT_FT_##SIDE##_FRAME_ID, biped_foot_ft_##side##_pack, m)); \
    }
    ENCODE_FOOT_FT(l, L, meas.wrench[0])
    ENCODE_FOOT_FT(r, R, meas.wrench[1])
#undef ENCODE_FOOT_FT
}

void RobotDevices::encode_imu(uint8_t counter, const plant::ImuSample& s) {
    biped_imu_data_t imu;
    biped_imu_data_init(&imu);
    imu.imu_counter = counter;
    imu.imu_pitch = biped_imu_data_imu_pitch_encode(SAT(IMU_DATA, IMU_PITCH, s.pitch_rad));
    imu.imu_pitch_rate = biped_imu_data_imu_pitch_rate_encode(SAT(IMU_DATA, IMU_PITCH_RATE, s.pitch_rate_rad_s));
    imu.imu_ax = biped_imu_data_imu_ax_encode(SAT(IMU_DATA, IMU_AX, s.ax_m_s2));
    imu.imu_az = biped_imu_data_imu_az_encode(SAT(IMU_DATA, IMU_AZ, s.az_m_s2));
    last_feedback_.push_back(seal(BIPED_IMU_DATA_FRAME_ID, biped_imu_data_pack, imu));
}

}  // namespace devices
