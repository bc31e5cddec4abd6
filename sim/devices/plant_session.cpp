#include "devices/plant_session.hpp"

#include "biped.h"   // generated from protocol/biped.dbc: the frame IDs
#include "biped_limits.h"   // ... and the control period, the SYNC's cycle time
#include "cli_numbers.hpp"
#include "plant/plant_params.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace devices {

// The session's numeric options, the one home of their ranges: the parser
// holds each value to its row, and --list-options publishes the rows, so
// the harness checks its own options against these before it starts.
struct SessionOption {
    const char* flag;
    const char* unit;
    double lo, hi;
    bool integer;
};
const SessionOption kSessionOptions[] = {
    {"--duration", "s", 0.001, 1.0e5, false},        // one control period at least
    {"--push", "N", -1000.0, 1000.0, false},         // negative pulls
    {"--push-start", "s", 0.0, 1.0e5, false},
    {"--push-duration", "s", 0.0, 1.0e5, false},
    {"--substeps", "", 1.0, 1000.0, true},           // physics sub-steps per control period
};

namespace {

double option_default(const std::string& flag) {
    const SessionOptions d;
    if (flag == "--duration") return static_cast<double>(d.cycles) * BIPED_CONTROL_PERIOD_S;
    if (flag == "--push") return d.plant.push_force_n;
    if (flag == "--push-start") return d.plant.push_start_s;
    if (flag == "--push-duration") return d.plant.push_duration_s;
    return d.plant.substeps;
}

std::string options_json() {
    std::string out = "[";
    for (const SessionOption& o : kSessionOptions)
        out += plant::json_row(out.size() == 1, o.flag, o.unit, o.lo, o.hi, o.integer, option_default(o.flag));
    return out + "]";
}

const SessionOption* find_option(const std::string& flag) {
    for (const SessionOption& o : kSessionOptions)
        if (flag == o.flag) return &o;
    return nullptr;
}

// Sets the option's value, held to its row first.
bool set_numeric(const SessionOption& o, double v, SessionOptions& opt, std::string& err) {
    if (v < o.lo || v > o.hi || (o.integer && v != std::floor(v))) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "%s needs %s %.10g..%.10g%s%s, got %.10g", o.flag,
                      o.integer ? "an integer" : "a value in", o.lo, o.hi, *o.unit ? " " : "", o.unit, v);
        err = buf;
        return false;
    }
    const std::string flag = o.flag;
    if (flag == "--duration") {
        opt.cycles = std::llround(v / BIPED_CONTROL_PERIOD_S);
    } else if (flag == "--push") {
        opt.plant.push_force_n = v;
    } else if (flag == "--push-start") {
        opt.plant.push_start_s = v;
    } else if (flag == "--push-duration") {
        opt.plant.push_duration_s = v;
    } else {
        opt.plant.substeps = static_cast<int>(v);
        opt.plant.physics_dt_s = BIPED_CONTROL_PERIOD_S / v;
    }
    return true;
}

}  // namespace

const char* session_options_help() {
    return "  --out DIR             write truth.csv and plant.json into DIR (required)\n"
           "  --duration S          session length in seconds of simulated time (default 10)\n"
           "  --push N              horizontal force at the base CoM in N (negative pulls; default 0)\n"
           "  --push-start S        push onset in s (default 1.8)\n"
           "  --push-duration S     push length in s (default 0.2)\n"
           "  --substeps N          physics sub-steps per 1 ms control period (default 5)\n"
           "  --param NAME=VALUE    set a plant parameter (repeatable; --list-params shows them all)\n"
           "  --list-params         print the parameters with units, ranges and defaults as JSON\n"
           "  --list-options        print the numeric options above with units, ranges and defaults as JSON\n"
           "  --end-on-fall         end the session 0.1 s after a fall (plant.json says when)\n"
           "  --no-truth            write no truth.csv (plant.json only)\n"
           "  --bus-log FILE        the session's record of the bus: every frame the plant handles, candump -L,\n"
           "                        stamped with simulated time (the same bytes on either transport)\n";
}

int parse_session_option(int argc, char** argv, int& i, SessionOptions& opt, std::string& err) {
    const std::string name = argv[i];
    if (name == "--list-params" || name == "--list-options") {
        std::printf("%s\n", name == "--list-params" ? plant::params_json().c_str() : options_json().c_str());
        std::exit(0);
    }
    const SessionOption* numeric = find_option(name);
    if (!numeric && name != "--out" && name != "--param" && name != "--bus-log") return 0;
    if (i + 1 >= argc) {
        err = name + " needs a value";
        return -1;
    }
    const char* value = argv[++i];
    if (name == "--out") {
        opt.out_dir = value;
        return 1;
    }
    if (name == "--bus-log") {
        opt.bus_log = value;
        return 1;
    }
    if (name == "--param") {
        err = plant::set_param(opt.plant, value);
        return err.empty() ? 1 : -1;
    }
    double v = 0.0;
    if (!cli::parse_double(value, v)) {
        err = name + " needs a number, got '" + value + "'";
        return -1;
    }
    return set_numeric(*numeric, v, opt, err) ? 1 : -1;
}

int parse_session_args(const char* prog, int argc, char** argv, SessionOptions& opt,
                       const ExtraOption& extra, void (*usage)(std::FILE*)) {
    for (int i = 1; i < argc; ++i) {
        std::string err;
        const std::string a = argv[i];
        int r = parse_session_option(argc, argv, i, opt, err);
        if (r == 0) r = extra(argc, argv, i, err);
        if (r < 0) {
            std::fprintf(stderr, "%s: %s (see --help)\n", prog, err.c_str());
            return 2;
        }
        if (r > 0) continue;
        if (a == "--help") {
            usage(stdout);
            return 0;
        }
        if (a == "--end-on-fall") {
            opt.end_on_fall = true;
            continue;
        }
        if (a == "--no-truth") {
            opt.truth = false;
            continue;
        }
        if (a != "--quiet") {
            std::fprintf(stderr, "%s: unknown or incomplete option '%s' (see --help)\n", prog, a.c_str());
            return 2;
        }
        opt.quiet = true;
    }
    if (opt.out_dir.empty()) {
        std::fprintf(stderr, "%s: --out DIR is required (see --help)\n", prog);
        return 2;
    }
    return -1;
}

PlantSession::PlantSession(const SessionOptions& opt)
    : opt_(opt), plant_(opt.plant), devices_(plant_), bus_log_(opt.bus_log, opt.bus_iface) {
    if (opt_.out_dir.empty()) throw std::runtime_error("--out DIR is required");
    if (!opt_.truth) return;
    const std::string path = opt_.out_dir + "/truth.csv";
    truth_ = std::fopen(path.c_str(), "w");
    if (!truth_) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
    plant::Plant::write_truth_header(truth_);
}

void PlantSession::flush() const {
    if (truth_) std::fflush(truth_);
    bus_log_.flush();
}

void PlantSession::move_outputs(const std::string& out_dir) {
    if (truth_) {
        const std::string from = opt_.out_dir + "/truth.csv", to = out_dir + "/truth.csv";
        std::fflush(truth_);
        std::FILE* in = std::fopen(from.c_str(), "r");
        std::FILE* out = std::fopen(to.c_str(), "w");
        if (!in || !out) {
            if (in) std::fclose(in);
            if (out) std::fclose(out);
            throw std::runtime_error("cannot copy " + from + " to " + to + ": " + std::strerror(errno));
        }
        char buf[1 << 16];
        for (size_t n; (n = std::fread(buf, 1, sizeof buf, in)) > 0;) std::fwrite(buf, 1, n, out);
        std::fclose(in);
        std::fclose(truth_);   // flushed: closing this process's copy writes nothing twice
        truth_ = out;
    }
    opt_.out_dir = out_dir;
}

PlantSession::~PlantSession() {
    if (truth_) std::fclose(truth_);
}

void PlantSession::on_frame(const Frame& frame, std::vector<Frame>& out) {
    if (done()) {
        // The plant is finished, the record not yet: the controller's last
        // outputs belong to the last cycle.
        if (!record_complete_) bus_log_.log(frame);
        record_complete_ = record_complete_ || frame.id == BIPED_FW_STATUS_FRAME_ID;
        return;
    }
    const size_t first_out = out.size();
    if (devices_.on_frame(frame, out)) {
        // A SYNC that stepped the plant opens the next cycle of the record.
        bus_log_.start_cycle(stepped_);
        if (truth_) plant_.write_truth_row(truth_);
        ++stepped_;
    }
    bus_log_.log(frame);
    for (size_t i = first_out; i < out.size(); ++i) bus_log_.log(out[i]);
}

// In lockstep every SYNC steps the plant once; in real-time mode a slow
// plant may lose SYNCs to a full socket queue, so the cycle number of the
// last SYNC ends the session too.
bool PlantSession::done() const {
    const plant::FallStatus& fall = plant_.fall();
    if (opt_.end_on_fall && fall.fell && plant_.time_s() >= fall.time_s + 0.1) return true;
    return stepped_ >= opt_.cycles ||
           (devices_.has_cycle() && static_cast<long long>(devices_.last_cycle()) + 1 >= opt_.cycles);
}

namespace {

// plant.json's model-validity members (docs/summary.md): per foot l, r.
// The bodies' dimensions, for whatever draws the robot from truth.csv.
std::string geometry_json(const plant::Config& c) {
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "\"geometry\": {\"thigh_len_m\": %.6g, \"shank_len_m\": %.6g, \"sole_heel_m\": %.6g,"
                  " \"sole_toe_m\": %.6g, \"ankle_height_m\": %.6g, \"base_length_m\": %.6g,"
                  " \"base_height_m\": %.6g, \"pad_thickness_m\": %.6g}",
                  c.thigh_len_m, c.shank_len_m, c.sole_heel_m, c.sole_toe_m, c.ankle_height_m, c.base_length_m,
                  c.base_height_m, c.pad.thickness_m);
    return buf;
}

std::string validity_json(const plant::ModelValidity& v) {
    std::string reasons;
    auto reason = [&reasons](bool ok, const char* name) {
        if (!ok) reasons += std::string(reasons.empty() ? "\"" : ", \"") + name + "\"";
    };
    reason(v.pad_ok(), "pad_bottomed");
    reason(v.stops_ok(), "joint_stop_torque");
    reason(v.plane_ok(), "out_of_plane");
    char buf[512];
    std::snprintf(buf, sizeof buf,
                  "\"model_valid\": %s, \"model_invalid_reasons\": [%s],\n"
                  " \"pad_max_penetration_m\": {\"l\": %.6f, \"r\": %.6f},"
                  " \"pad_bottomed_s\": {\"l\": %.4f, \"r\": %.4f},\n"
                  " \"joint_stop_max_torque_nm\": %.3f",
                  v.valid() ? "true" : "false", reasons.c_str(), v.max_penetration_m[0], v.max_penetration_m[1],
                  v.pad_bottomed_s[0], v.pad_bottomed_s[1], v.max_stop_torque_nm);
    return buf;
}

}  // namespace

void PlantSession::write_report(double wall_s, const std::string& transport) const {
    flush();
    const std::string path = opt_.out_dir + "/plant.json";
    std::FILE* f = std::fopen(path.c_str(), "w");
    if (!f) return;
    const plant::FallStatus& fall = plant_.fall();
    const Counters& c = devices_.counters();
    const plant::BodyState base = plant_.body(0);
    const std::array<double, 6> tau = devices_.applied_torques_nm();
    std::fprintf(f,
                 "{\"transport\": \"%s\", \"cycles\": %lld, \"sim_time_s\": %.6f, \"wall_s\": %.6f,\n"
                 " \"fell\": %s, \"fall_reason\": \"%s\", \"fall_time_s\": %.4f,\n"
                 " \"nominal_base_height_m\": %.6f, \"base_x0_m\": %.6f, \"base_x_final_m\": %.6f,"
                 " \"base_z_final_m\": %.6f,\n"
                 " \"max_out_of_plane_m\": %.3e, \"substeps\": %d,\n"
                 " %s,\n"
                 " %s,\n"
                 " \"devices\": {\"rx_ignored\": %u, \"rx_bad_len\": %u, \"rx_bad_crc\": %u,"
                 " \"rx_out_of_range\": %u, \"rx_stale\": %u, \"cmd_missing\": %u,"
                 " \"drive_timeouts\": %u, \"sync_repeats\": %u},\n"
                 " \"exit_reason\": \"%s\", \"drive_tau_at_exit_nm\": [%.3f, %.3f, %.3f, %.3f, %.3f, %.3f]}\n",
                 transport.c_str(), stepped_, plant_.time_s(), wall_s, fall.fell ? "true" : "false",
                 fall.reason.c_str(), fall.time_s, plant_.nominal_base_height_m(), opt_.plant.base_x0_m, base.x_m,
                 base.z_m,
                 plant_.max_out_of_plane_m(), opt_.plant.substeps, validity_json(plant_.validity()).c_str(),
                 geometry_json(opt_.plant).c_str(), c.rx_ignored, c.rx_bad_len,
                 c.rx_bad_crc, c.rx_out_of_range, c.rx_stale, c.cmd_missing, c.drive_timeouts,
                 c.sync_repeats, exit_reason_.c_str(), tau[0], tau[1], tau[2], tau[3], tau[4], tau[5]);
    std::fclose(f);
}

}  // namespace devices
