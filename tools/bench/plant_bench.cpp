// plant-bench: the ODE plant alone, for speed figures (make bench).
//
// No controller and no bus: the robot starts standing on the pad at the
// default Config posture and gets zero joint torques, so what is timed is
// the physics (dWorldStep, the pad model, the per-period bookkeeping) and
// nothing else. Simulated time advances in 1 ms control periods exactly as
// in a session (Plant::step() once per period); --substeps sets how many
// physics steps a period is cut into, so the physics step is 1 ms / N.
//
// The wall clock (steady_clock) is read only around the stepping loop, to
// report speed (docs/protocol.md, "The cycle"); the simulation itself never sees it. The
// result is one JSON line on stdout, so tools/biped_hil/bench/plant.py can
// parse it without scraping text.
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "cli_numbers.hpp"
#include "plant/plant.hpp"

namespace {

constexpr int kExitUsage = 2;
constexpr double kPeriodS = 1.0e-3;   // control period, as in every session (docs/protocol.md)

void usage(std::FILE* out) {
    std::fprintf(out,
                 "usage: plant-bench [--duration S] [--substeps N]\n"
                 "Runs the ODE plant alone (no controller, no bus): the robot starts standing on\n"
                 "the pad with zero joint torques and is stepped one 1 ms period at a time.\n"
                 "Prints one JSON line: substeps, duration_s, wall_s, substeps_per_s,\n"
                 "realtime_factor, us_per_substep (plus the fall status and the feet's load\n"
                 "at the end, for context).\n\n"
                 "  --duration S   simulated time in seconds, a whole number of ms (default 5)\n"
                 "  --substeps N   physics sub-steps per 1 ms period, step = 1 ms / N (default 5)\n"
                 "  --help         this text\n\n"
                 "exit codes: 0 done, 1 the plant failed (e.g. diverged), 2 bad arguments\n");
}



int bad_arg(const std::string& why) {
    std::fprintf(stderr, "plant-bench: %s (see --help)\n", why.c_str());
    return kExitUsage;
}

// JSON has no NaN or infinity; a zero wall time (impossible in practice, but
// cheap to guard) must not produce an unparsable line.
std::string num(double v) {
    if (!std::isfinite(v)) return "null";
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.6g", v);
    return buf;
}

// Fall reasons are fixed identifiers (plant.hpp), but escape the two JSON
// metacharacters anyway so the line stays valid whatever the plant reports.
std::string json_string(const std::string& s) {
    std::string out = "\"";
    for (char c : s) {
        if (c == '"' || c == '\\') out += '\\';
        out += c;
    }
    return out + "\"";
}

}  // namespace

int main(int argc, char** argv) {
    double duration_s = 5.0;
    long substeps = plant::Config{}.substeps;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--help" || a == "-h") {
            usage(stdout);
            return 0;
        }
        if (a != "--duration" && a != "--substeps") return bad_arg("unknown argument '" + a + "'");
        if (i + 1 >= argc) return bad_arg(a + " needs a value");
        const char* v = argv[++i];
        if (a == "--duration") {
            // The upper bound only keeps the period count far from overflow
            // and a typo from running for hours.
            if (!cli::parse_double(v, duration_s) || !(duration_s > 0.0) || duration_s > 1.0e5)
                return bad_arg("--duration needs seconds in (0, 1e5], got '" + std::string(v) + "'");
        } else {
            // 1000 sub-steps (1 us) is far finer than any useful step and
            // keeps the product with the period count in range.
            if (!cli::parse_long(v, substeps) || substeps < 1 || substeps > 1000)
                return bad_arg("--substeps needs an integer in [1, 1000], got '" + std::string(v) + "'");
        }
    }

    // Simulated time is a whole number of control periods; reject a duration
    // that is not, rather than silently timing a different one.
    const double periods_f = std::round(duration_s / kPeriodS);
    if (periods_f < 1.0 || std::abs(periods_f * kPeriodS - duration_s) > 1e-9)
        return bad_arg("--duration must be a whole number of 1 ms periods, got " + num(duration_s));
    const long long periods = static_cast<long long>(periods_f);

    plant::Config cfg;   // default posture, standing on the pad, no push
    cfg.substeps = static_cast<int>(substeps);
    cfg.physics_dt_s = kPeriodS / static_cast<double>(substeps);
    const std::array<double, plant::kNumJoints> zero{};

    try {
        plant::Plant p(cfg);
        p.set_joint_torques(zero);   // held for the whole run: the plant keeps the last torques
        // Construction (ODE init, placement) is outside the timed region: it
        // is a one-off cost, not part of the per-step speed.
        const auto t0 = std::chrono::steady_clock::now();
        for (long long k = 0; k < periods; ++k) p.step();
        const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

        const double sim_s = p.time_s();
        const double n_sub = static_cast<double>(periods) * static_cast<double>(substeps);
        const plant::FallStatus& fall = p.fall();
        // With zero torques the legs are expected to fold. The fall status and
        // the load on the feet at the end are printed so a reader knows which
        // motion was timed and whether the pad was still in use.
        const double feet_fz = p.foot_wrench(0).fz_n + p.foot_wrench(1).fz_n;
        std::printf("{\"substeps\": %ld, \"duration_s\": %s, \"wall_s\": %s, \"substeps_per_s\": %s, "
                    "\"realtime_factor\": %s, \"us_per_substep\": %s, \"fell\": %s, "
                    "\"fall_time_s\": %s, \"fall_reason\": %s, \"feet_fz_end_n\": %s}\n",
                    substeps, num(sim_s).c_str(), num(wall_s).c_str(), num(n_sub / wall_s).c_str(),
                    num(sim_s / wall_s).c_str(), num(1e6 * wall_s / n_sub).c_str(),
                    fall.fell ? "true" : "false", fall.fell ? num(fall.time_s).c_str() : "null",
                    json_string(fall.reason).c_str(), num(feet_fz).c_str());
        return 0;
    } catch (const std::exception& e) {
        // e.g. "integration diverged": a plant failure, not a usage error.
        std::fprintf(stderr, "plant-bench: %s\n", e.what());
        return 1;
    }
}
