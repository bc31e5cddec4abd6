#include "plant/plant_params.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace plant {

namespace {

// Ranges are what the model can represent: masses, lengths and the pad's
// thickness and stiffness must be positive. Whether a combination makes a
// robot (a sole of zero length, say) is the Plant constructor's call.
const ParamSpec kParams[] = {
    {"base_mass_kg", "kg", 1e-06, 1000, false,
     [](const Config& c) { return c.base_mass_kg; }, [](Config& c, double v) { c.base_mass_kg = v; }},
    {"thigh_mass_kg", "kg", 1e-06, 100, false,
     [](const Config& c) { return c.thigh_mass_kg; }, [](Config& c, double v) { c.thigh_mass_kg = v; }},
    {"thigh_len_m", "m", 1e-06, 2, false,
     [](const Config& c) { return c.thigh_len_m; }, [](Config& c, double v) { c.thigh_len_m = v; }},
    {"shank_mass_kg", "kg", 1e-06, 100, false,
     [](const Config& c) { return c.shank_mass_kg; }, [](Config& c, double v) { c.shank_mass_kg = v; }},
    {"shank_len_m", "m", 1e-06, 2, false,
     [](const Config& c) { return c.shank_len_m; }, [](Config& c, double v) { c.shank_len_m = v; }},
    {"foot_mass_kg", "kg", 1e-06, 100, false,
     [](const Config& c) { return c.foot_mass_kg; }, [](Config& c, double v) { c.foot_mass_kg = v; }},
    {"sole_heel_m", "m", 0, 0.5, false,
     [](const Config& c) { return c.sole_heel_m; }, [](Config& c, double v) { c.sole_heel_m = v; }},
    {"sole_toe_m", "m", 0, 0.5, false,
     [](const Config& c) { return c.sole_toe_m; }, [](Config& c, double v) { c.sole_toe_m = v; }},
    {"ankle_height_m", "m", 1e-06, 0.5, false,
     [](const Config& c) { return c.ankle_height_m; }, [](Config& c, double v) { c.ankle_height_m = v; }},
    {"base_height_m", "m", 1e-06, 2, false,
     [](const Config& c) { return c.base_height_m; }, [](Config& c, double v) { c.base_height_m = v; }},
    {"base_length_m", "m", 1e-06, 2, false,
     [](const Config& c) { return c.base_length_m; }, [](Config& c, double v) { c.base_length_m = v; }},
    {"pad_thickness_m", "m", 1e-06, 0.1, false,
     [](const Config& c) { return c.pad.thickness_m; }, [](Config& c, double v) { c.pad.thickness_m = v; }},
    {"pad_k0_n_per_m", "N/m", 1e-06, 100000000.0, false,
     [](const Config& c) { return c.pad.k0_n_per_m; }, [](Config& c, double v) { c.pad.k0_n_per_m = v; }},
    {"pad_alpha_s_per_m", "s/m", 0, 100, false,
     [](const Config& c) { return c.pad.alpha_s_per_m; }, [](Config& c, double v) { c.pad.alpha_s_per_m = v; }},
    {"pad_kh_n_per_m", "N/m", 1e-06, 1000000000.0, false,
     [](const Config& c) { return c.pad.kh_n_per_m; }, [](Config& c, double v) { c.pad.kh_n_per_m = v; }},
    {"pad_bh_ns_per_m", "N.s/m", 0, 10000000.0, false,
     [](const Config& c) { return c.pad.bh_ns_per_m; }, [](Config& c, double v) { c.pad.bh_ns_per_m = v; }},
    {"friction_mu", "", 0, 10, false,
     [](const Config& c) { return c.pad.friction_mu; }, [](Config& c, double v) { c.pad.friction_mu = v; }},
    {"contact_points", "", 2, 64, true,
     [](const Config& c) { return static_cast<double>(c.contact_points); }, [](Config& c, double v) { c.contact_points = static_cast<int>(v); }},
    {"gravity_m_s2", "m/s^2", 0, 100, false,
     [](const Config& c) { return c.gravity_m_s2; }, [](Config& c, double v) { c.gravity_m_s2 = v; }},
    {"base_x0_m", "m", -100, 100, false,
     [](const Config& c) { return c.base_x0_m; }, [](Config& c, double v) { c.base_x0_m = v; }},
    {"base_z0_m", "m", 0, 100, false,
     [](const Config& c) { return c.base_z0_m; }, [](Config& c, double v) { c.base_z0_m = v; }},
    {"base_pitch0_rad", "rad", -1.5, 1.5, false,
     [](const Config& c) { return c.base_pitch0_rad; }, [](Config& c, double v) { c.base_pitch0_rad = v; }},
    {"q0_hip_l_rad", "rad", -3.2, 3.2, false,
     [](const Config& c) { return c.q0_rad[0]; }, [](Config& c, double v) { c.q0_rad[0] = v; }},
    {"q0_knee_l_rad", "rad", -3.2, 3.2, false,
     [](const Config& c) { return c.q0_rad[1]; }, [](Config& c, double v) { c.q0_rad[1] = v; }},
    {"q0_ankle_l_rad", "rad", -3.2, 3.2, false,
     [](const Config& c) { return c.q0_rad[2]; }, [](Config& c, double v) { c.q0_rad[2] = v; }},
    {"q0_hip_r_rad", "rad", -3.2, 3.2, false,
     [](const Config& c) { return c.q0_rad[3]; }, [](Config& c, double v) { c.q0_rad[3] = v; }},
    {"q0_knee_r_rad", "rad", -3.2, 3.2, false,
     [](const Config& c) { return c.q0_rad[4]; }, [](Config& c, double v) { c.q0_rad[4] = v; }},
    {"q0_ankle_r_rad", "rad", -3.2, 3.2, false,
     [](const Config& c) { return c.q0_rad[5]; }, [](Config& c, double v) { c.q0_rad[5] = v; }},
    {"start_on_ground", "0/1", 0, 1, true,
     [](const Config& c) { return c.start_on_ground ? 1.0 : 0.0; }, [](Config& c, double v) { c.start_on_ground = v != 0.0; }},
    {"push_body", "0/1/2", 0, 2, true,
     [](const Config& c) { return static_cast<double>(c.push_body); },
     [](Config& c, double v) { c.push_body = static_cast<int>(v); }},
    {"hang_base", "0/1", 0, 1, true,
     [](const Config& c) { return c.hang_base ? 1.0 : 0.0; }, [](Config& c, double v) { c.hang_base = v != 0.0; }},
    {"joint_limits", "0/1", 0, 1, true,
     [](const Config& c) { return c.joint_limits ? 1.0 : 0.0; }, [](Config& c, double v) { c.joint_limits = v != 0.0; }},
    {"noise_seed", "", 0, 4294967295.0, true,
     [](const Config& c) { return static_cast<double>(c.noise.seed); }, [](Config& c, double v) { c.noise.seed = static_cast<uint64_t>(v); }},
    {"noise_enc_rad", "rad", 0, 1, false,
     [](const Config& c) { return c.noise.enc_rad; }, [](Config& c, double v) { c.noise.enc_rad = v; }},
    {"bias_enc_rad", "rad", -1, 1, false,
     [](const Config& c) { return c.noise.enc_bias_rad; }, [](Config& c, double v) { c.noise.enc_bias_rad = v; }},
    {"noise_vel_rad_s", "rad/s", 0, 10, false,
     [](const Config& c) { return c.noise.vel_rad_s; }, [](Config& c, double v) { c.noise.vel_rad_s = v; }},
    {"noise_torque_nm", "N.m", 0, 10, false,
     [](const Config& c) { return c.noise.torque_nm; }, [](Config& c, double v) { c.noise.torque_nm = v; }},
    {"noise_ft_force_n", "N", 0, 100, false,
     [](const Config& c) { return c.noise.ft_force_n; }, [](Config& c, double v) { c.noise.ft_force_n = v; }},
    {"bias_ft_fz_n", "N", -100, 100, false,
     [](const Config& c) { return c.noise.ft_fz_bias_n; }, [](Config& c, double v) { c.noise.ft_fz_bias_n = v; }},
    {"noise_ft_moment_nm", "N.m", 0, 10, false,
     [](const Config& c) { return c.noise.ft_moment_nm; }, [](Config& c, double v) { c.noise.ft_moment_nm = v; }},
    {"noise_imu_pitch_rad", "rad", 0, 1, false,
     [](const Config& c) { return c.noise.imu_pitch_rad; }, [](Config& c, double v) { c.noise.imu_pitch_rad = v; }},
    {"bias_imu_pitch_rad", "rad", -1, 1, false,
     [](const Config& c) { return c.noise.imu_pitch_bias_rad; }, [](Config& c, double v) { c.noise.imu_pitch_bias_rad = v; }},
    {"noise_imu_rate_rad_s", "rad/s", 0, 10, false,
     [](const Config& c) { return c.noise.imu_rate_rad_s; }, [](Config& c, double v) { c.noise.imu_rate_rad_s = v; }},
    {"bias_imu_rate_rad_s", "rad/s", -10, 10, false,
     [](const Config& c) { return c.noise.imu_rate_bias_rad_s; }, [](Config& c, double v) { c.noise.imu_rate_bias_rad_s = v; }},
    {"noise_imu_acc_m_s2", "m/s^2", 0, 100, false,
     [](const Config& c) { return c.noise.imu_acc_m_s2; }, [](Config& c, double v) { c.noise.imu_acc_m_s2 = v; }},
    {"sensor_delay_cycles", "cycles", 0, 50, true,
     [](const Config& c) { return static_cast<double>(c.sensor_delay_cycles); },
     [](Config& c, double v) { c.sensor_delay_cycles = static_cast<int>(v); }},
};

}  // namespace

const ParamSpec* param_table(int* count) {
    *count = static_cast<int>(sizeof(kParams) / sizeof(kParams[0]));
    return kParams;
}

std::string set_param(Config& cfg, const std::string& assignment) {
    const size_t eq = assignment.find('=');
    if (eq == std::string::npos) return "--param needs NAME=VALUE, got '" + assignment + "'";
    const std::string name = assignment.substr(0, eq), value = assignment.substr(eq + 1);
    for (const ParamSpec& p : kParams) {
        if (name != p.name) continue;
        char* end = nullptr;
        errno = 0;
        const double v = std::strtod(value.c_str(), &end);
        if (errno != 0 || end == value.c_str() || *end != '\0' || !std::isfinite(v))
            return "parameter " + name + " needs a number, got '" + value + "'";
        if (v < p.lo || v > p.hi || (p.integer && v != std::floor(v))) {
            char range[96];
            std::snprintf(range, sizeof range, "%s in [%g, %g]", p.integer ? "an integer" : "a value", p.lo, p.hi);
            return "parameter " + name + " = " + value + " is impossible: it needs " + range;
        }
        p.set(cfg, v);
        return "";
    }
    return "unknown parameter '" + name + "' (biped-sim --list-params shows them)";
}

std::string json_row(bool first, const char* name, const char* unit, double lo, double hi, bool integer,
                     double def) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "%s{\"name\": \"%s\", \"unit\": \"%s\", \"min\": %.17g, \"max\": %.17g, "
                  "\"integer\": %s, \"default\": %.17g}",
                  first ? "" : ",\n ", name, unit, lo, hi, integer ? "true" : "false", def);
    return buf;
}

std::string params_json() {
    const Config defaults;
    std::string out = "[";
    for (const ParamSpec& p : kParams)
        out += json_row(out.size() == 1, p.name, p.unit, p.lo, p.hi, p.integer, p.get(defaults));
    return out + "]";
}

}  // namespace plant
