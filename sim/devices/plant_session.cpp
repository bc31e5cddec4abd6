#include "devices/plant_session.hpp"

#include "cli_numbers.hpp"
#include "plant/plant_params.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <stdexcept>

namespace devices {

const char* session_options_help() {
    return "  --out DIR             write truth.csv and plant.json into DIR (required)\n"
           "  --duration S          session length in seconds of simulated time (default 10)\n"
           "  --push N              horizontal force at the base CoM in N (negative pulls; default 0)\n"
           "  --push-start S        push onset in s (default 1.8)\n"
           "  --push-duration S     push length in s (default 0.2)\n"
           "  --substeps N          physics sub-steps per 1 ms control period (default 10)\n"
           "  --param NAME=VALUE    set a plant parameter (repeatable; --list-params shows them all)\n"
           "  --list-params         print the parameters with units, ranges and defaults as JSON\n"
           "  --end-on-fall         end the session 0.1 s after a fall (plant.json says when)\n";
}

int parse_session_option(int argc, char** argv, int& i, SessionOptions& opt, std::string& err) {
    const std::string name = argv[i];
    if (name == "--list-params") {
        std::printf("%s\n", plant::params_json().c_str());
        std::exit(0);
    }
    static const char* const names[] = {"--out", "--duration", "--push", "--push-start",
                                        "--push-duration", "--substeps", "--param"};
    bool known = false;
    for (const char* n : names) known = known || name == n;
    if (!known) return 0;
    if (i + 1 >= argc) {
        err = name + " needs a value";
        return -1;
    }
    const char* value = argv[++i];
    if (name == "--out") {
        opt.out_dir = value;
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
    if (name == "--duration") {
        if (v <= 0.0 || v > 1.0e5) {
            err = "--duration needs 0 < S <= 100000";
            return -1;
        }
        opt.cycles = std::llround(v * 1000.0);
    } else if (name == "--push") {
        if (std::fabs(v) > 1000.0) {
            err = "--push needs |N| <= 1000";
            return -1;
        }
        opt.plant.push_force_n = v;
    } else if (name == "--push-start") {
        if (v < 0.0) {
            err = "--push-start needs S >= 0";
            return -1;
        }
        opt.plant.push_start_s = v;
    } else if (name == "--push-duration") {
        if (v < 0.0) {
            err = "--push-duration needs S >= 0";
            return -1;
        }
        opt.plant.push_duration_s = v;
    } else {
        if (v < 1.0 || v > 1000.0 || v != std::floor(v)) {
            err = "--substeps needs an integer 1..1000";
            return -1;
        }
        opt.plant.substeps = static_cast<int>(v);
        opt.plant.physics_dt_s = 1.0e-3 / v;
    }
    return 1;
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
    : opt_(opt), plant_(opt.plant), devices_(plant_) {
    if (opt_.out_dir.empty()) throw std::runtime_error("--out DIR is required");
    const std::string path = opt_.out_dir + "/truth.csv";
    truth_ = std::fopen(path.c_str(), "w");
    if (!truth_) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
    plant::Plant::write_truth_header(truth_);
}

PlantSession::~PlantSession() {
    if (truth_) std::fclose(truth_);
}

void PlantSession::on_frame(const Frame& frame, std::vector<Frame>& out) {
    if (done()) return;
    if (devices_.on_frame(frame, out)) {
        plant_.write_truth_row(truth_);
        ++stepped_;
    }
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

void PlantSession::write_report(double wall_s, const std::string& transport) const {
    if (truth_) std::fflush(truth_);
    const std::string path = opt_.out_dir + "/plant.json";
    std::FILE* f = std::fopen(path.c_str(), "w");
    if (!f) return;
    const plant::FallStatus& fall = plant_.fall();
    const Counters& c = devices_.counters();
    const plant::BodyState base = plant_.body(0);
    std::fprintf(f,
                 "{\"transport\": \"%s\", \"cycles\": %lld, \"sim_time_s\": %.6f, \"wall_s\": %.6f,\n"
                 " \"fell\": %s, \"fall_reason\": \"%s\", \"fall_time_s\": %.4f,\n"
                 " \"nominal_base_height_m\": %.6f, \"base_x0_m\": %.6f, \"base_x_final_m\": %.6f,"
                 " \"base_z_final_m\": %.6f,\n"
                 " \"max_out_of_plane_m\": %.3e, \"substeps\": %d,\n"
                 " \"devices\": {\"rx_ignored\": %u, \"rx_bad_len\": %u, \"rx_bad_crc\": %u,"
                 " \"rx_out_of_range\": %u, \"rx_stale\": %u, \"cmd_missing\": %u,"
                 " \"drive_timeouts\": %u, \"sync_repeats\": %u}}\n",
                 transport.c_str(), stepped_, plant_.time_s(), wall_s, fall.fell ? "true" : "false",
                 fall.reason.c_str(), fall.time_s, plant_.nominal_base_height_m(), opt_.plant.base_x0_m, base.x_m,
                 base.z_m,
                 plant_.max_out_of_plane_m(), opt_.plant.substeps, c.rx_ignored, c.rx_bad_len,
                 c.rx_bad_crc, c.rx_out_of_range, c.rx_stale, c.cmd_missing, c.drive_timeouts,
                 c.sync_repeats);
    std::fclose(f);
}

}  // namespace devices
