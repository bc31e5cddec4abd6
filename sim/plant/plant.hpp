// Planar biped plant: the paper's robot (Table 1) on a compliant pad (Eq. 14),
// integrated with ODE's dWorldStep at fixed physics sub-steps.
//
// Conventions (used everywhere in the project):
//   world x forward, z up, pitch positive about +y (a vertical link whose top
//   moves towards +x has positive pitch). ODE works in its XY plane; the plant
//   maps robot (x, z, pitch) to ODE (X, Y, -rotZ) internally and nothing
//   outside plant.cpp sees ODE coordinates.
//   Joint order: 0 hip_l, 1 knee_l, 2 ankle_l, 3 hip_r, 4 knee_r, 5 ankle_r.
//   Joint angle q = pitch(child) - pitch(parent); a positive torque tau on a
//   joint accelerates q positively (it acts +tau on the child, -tau on the
//   parent).
//   Body order: 0 base, 1 thigh_l, 2 shank_l, 3 foot_l, 4 thigh_r, 5 shank_r,
//   6 foot_r.
#pragma once

#include <array>
#include <cstdint>
#include <cstdio>
#include <string>

#include "plant/pad_contact.hpp"

namespace plant {

constexpr int kNumJoints = 6;
constexpr int kNumBodies = 7;
extern const char* const kBodyNames[kNumBodies];
extern const char* const kJointNames[kNumJoints];

struct Config {
    // Table 1 (masses in kg, lengths in m).
    double base_mass_kg = 10.0;
    double thigh_mass_kg = 1.0, thigh_len_m = 0.3;
    double shank_mass_kg = 1.0, shank_len_m = 0.3;
    double foot_mass_kg = 1.0;
    double sole_heel_m = 0.05, sole_toe_m = 0.05;   // sole extent behind/ahead of the ankle
    double ankle_height_m = 0.04;                    // ankle axis above the rigid sole
    double base_height_m = 0.30;                     // base body extent for its inertia (box)
    double base_length_m = 0.20;

    // Pad (Eq. 14, Table 2). Per foot; split over contact_points.
    PadParams pad;
    int contact_points = 2;

    // Integration: control period = physics_dt_s * substeps; the default sub-step is the
    // largest the convergence study accepts (tests/test_plant_physics.py::test_substep_is_converged).
    double physics_dt_s = 2.0e-4;
    int substeps = 5;
    double gravity_m_s2 = 9.81;

    // Initial posture: base pose and joint angles; the plant places the
    // robot so that the lower foot sole touches the pad surface unloaded
    // (p = 0) when start_on_ground is true, else at base_z0_m.
    double base_x0_m = 0.0;
    double base_z0_m = 0.0;
    double base_pitch0_rad = 0.0;
    std::array<double, kNumJoints> q0_rad{{-0.3, 0.6, -0.3, -0.3, 0.6, -0.3}};
    bool start_on_ground = true;

    // Joint stops (rad), per leg joint (hip, knee, ankle), as ODE stops
    // (docs/plant.md, "Model and assumptions").
    bool joint_limits = true;
    std::array<double, 3> q_min_rad{{-1.7, -0.05, -0.8}};
    std::array<double, 3> q_max_rad{{0.7, 2.4, 0.8}};

    // Test rig: the base held fixed in the world at (base_x0_m, base_z0_m)
    // (legs swinging free), instead of standing on the ground.
    bool hang_base = false;

    // Sensor noise (1-sigma) and bias, applied by the device models; all
    // zero by default. The seed makes a noisy run repeatable.
    struct SensorNoise {
        uint64_t seed = 1;
        double enc_rad = 0, enc_bias_rad = 0;
        double vel_rad_s = 0;
        double torque_nm = 0;
        double ft_force_n = 0, ft_fz_bias_n = 0;
        double ft_moment_nm = 0;
        double imu_pitch_rad = 0, imu_pitch_bias_rad = 0;
        double imu_rate_rad_s = 0, imu_rate_bias_rad_s = 0;
        double imu_acc_m_s2 = 0;
    } noise;
    // The sensors' latency: every device reports, under SYNC(k)'s counter,
    // what it measured delay cycles before (a filter's or a sampler's lag).
    int sensor_delay_cycles = 0;

    // Disturbance: horizontal force at the base CoM.
    double push_force_n = 0.0;
    double push_start_s = 0.0;
    double push_duration_s = 0.0;
    // Where the push acts: 0 the base CoM (the paper's), 1 / 2 the left / right
    // ankle, below the F/T sensor, so the sensor reads it (sensed_wrench) while
    // truth's wrench stays the ground's: the swing-foot impedance test.
    int push_body = 0;
};

// The push window in whole control cycles: its onset and its length each go
// to the nearest cycle (half a cycle up), so any number a user types gives
// the same window, whatever binary floating point makes of it (docs/plant.md).
struct PushWindow {
    uint64_t first_cycle;   // the first cycle pushed, from cycle 0 at t = 0
    uint64_t cycles;        // how many
};
uint64_t cycle_nearest(double t_s, const Config& c);
PushWindow push_window(const Config& c);

struct FootWrench {       // ground on foot, world frame, moment about the ankle
    double fx_n = 0, fz_n = 0, my_nm = 0;
};

struct ImuSample {        // IMU on the base at the hip axis
    double pitch_rad = 0, pitch_rate_rad_s = 0;
    double ax_m_s2 = 0, az_m_s2 = 0;   // specific force in the base (IMU) frame
};

struct BodyState {        // CoM state, world frame
    double x_m = 0, z_m = 0, pitch_rad = 0, vx_m_s = 0, vz_m_s = 0, wy_rad_s = 0;
};

struct FallStatus {
    bool fell = false;
    double time_s = 0.0;
    std::string reason;   // "", "base_low", "base_pitch", "body_contact:<name>", "foot_tipped:<l|r>"
};

// Whether a run stayed inside the plant's model up to its fall: the pad within
// Eq. 14's range, no stop carrying more than a drive can (a crash: ODE's stops
// are rigid), no drift off the plane (docs/plant.md, "Staying inside the model").
constexpr double kStopTorqueBound_nm = 100.0;   // the drives' range (LEG_FB / DRIVE frames)
constexpr double kOutOfPlaneBound_m = 1e-6;

struct ModelValidity {
    std::array<double, 2> max_penetration_m{};   // deepest sole point per foot (l, r), over every sub-step
    std::array<double, 2> pad_bottomed_s{};      // time a point of that foot was past Eq. 14's range
    double max_stop_torque_nm = 0.0;             // a stop's torque, averaged over a control period
    double max_out_of_plane_m = 0.0;
    bool pad_ok() const { return pad_bottomed_s[0] == 0.0 && pad_bottomed_s[1] == 0.0; }
    bool stops_ok() const { return max_stop_torque_nm <= kStopTorqueBound_nm; }
    bool plane_ok() const { return max_out_of_plane_m <= kOutOfPlaneBound_m; }
    bool valid() const { return pad_ok() && stops_ok() && plane_ok(); }
};

class Plant {
public:
    // Throws std::invalid_argument for an impossible Config (a mass or a
    // length <= 0, no pad, a posture outside the joint stops).
    explicit Plant(const Config& cfg);
    ~Plant();
    Plant(const Plant&) = delete;
    Plant& operator=(const Plant&) = delete;

    // Torques held constant over the next control period (saturation is the
    // drive's job, not the plant's).
    void set_joint_torques(const std::array<double, kNumJoints>& tau_nm);
    // Integrates one control period. Throws std::runtime_error if the state
    // diverges, so the caller can still close its logs; set_joint_torques
    // refuses a non-finite torque (std::invalid_argument).
    void step();
    const Config& config() const;
    // A new push force for a window that has not begun (cycles() <=
    // push_window().first_cycle); else std::logic_error. For runs forked from one
    // unpushed prefix (biped-inproc --scan).
    void set_push_force(double force_n);
    // For probes (sim/rig/dyn_probe.cpp): every body placed and moving by this state
    // (base velocity world frame, at its CoM; with hang_base held there), pad anchors
    // forgotten, time kept. std::invalid_argument: a non-finite value, an angle past a stop.
    void set_state(double base_x, double base_z, double base_pitch, const std::array<double, kNumJoints>& q,
                   const std::array<double, kNumJoints>& qd, double base_vx, double base_vz, double base_wy);

    double time_s() const;
    uint64_t cycles() const;

    std::array<double, kNumJoints> joint_q_rad() const;
    std::array<double, kNumJoints> joint_qd_rad_s() const;
    std::array<double, kNumJoints> joint_tau_nm() const;   // applied torque
    FootWrench foot_wrench(int side) const;                 // 0 left, 1 right; averaged over the last period
    FootWrench sensed_wrench(int side) const;               // what the foot's F/T sensor sees: ground + a foot push
    ImuSample imu() const;
    BodyState body(int index) const;
    double true_zmp_x_m() const;                            // from the contact forces, world x
    double push_fx_n() const;                               // push applied in the last period
    double nominal_base_height_m() const;                   // base z at the initial posture
    const FallStatus& fall() const;                         // latched at first fall
    double max_out_of_plane_m() const;                      // worst drift seen so far
    const ModelValidity& validity() const;                  // up to the fall, if any

    // truth.csv: one header, one row per control period (docs/truth.md).
    static void write_truth_header(std::FILE* f);
    void write_truth_row(std::FILE* f) const;

private:
    struct Impl;
    Impl* impl_;
};

}  // namespace plant
