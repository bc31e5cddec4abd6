// dyn-probe: the ODE plant's generalized accelerations for given states and
// joint torques, as the reference of the firmware's floating-base model
// (tests/test_fbd.py).
//
// The robot floats high above the pad (no contact, no joint stops) and is
// stepped with physics sub-steps of --dt; the acceleration is the velocity
// difference over one sub-step divided by dt.
//
// Why the warm-up steps: dWorldStep enforces the hinges at the velocity
// level, J(x_n) v_{n+1} = -ERP/dt * error(x_n). From an exactly consistent
// state the first step therefore gives J a = 0 instead of J a = -Jdot v: the
// centripetal part of the constraint forces, i.e. the whole C(q, qd) qd of
// the joint space, is missing. The next steps see the position error that
// this leaves and correct it through ERP, and the error settles at the value
// where the correction equals -Jdot v (a decay of (1 - ERP) per step, 0.8 by
// ODE's default). After that the per-step acceleration is the true one to
// O(dt). The probe therefore reports the acceleration of the step after the
// warm-up, together with the state at the start of that step.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "cli_numbers.hpp"
#include "plant/plant.hpp"

namespace {

constexpr int kExitUsage = 2;
constexpr int kRecord = 24;   // base pose 3, q 6, base velocity 3, qd 6, tau 6

void usage(std::FILE* out) {
    std::fprintf(out,
                 "usage: dyn-probe [--dt S] [--warmup N] < records\n"
                 "Reads records of 24 numbers from stdin (any white space between them):\n"
                 "  base_x base_z base_pitch q[6] base_vx base_vz base_wy qd[6] tau[6]\n"
                 "(robot units: m, rad, m/s, rad/s, N.m; joints hip_l knee_l ankle_l hip_r knee_r ankle_r).\n"
                 "For each, the plant (in the air, no joint stops) is set to that state with those\n"
                 "torques, stepped N warm-up sub-steps of S seconds and one more, and one JSON line\n"
                 "is printed:\n"
                 "  bodies  [x, z, pitch, vx, vz, wy] of the 7 bodies right after the state was set\n"
                 "  q, qd   base x, z, pitch + 6 joints at the start of the measured sub-step\n"
                 "  qdd     (qd after - qd before) / S over that sub-step\n"
                 "  fz_max  the largest foot contact force seen (0 when the robot is clear of the pad)\n\n"
                 "  --dt S      physics sub-step, (0, 1e-3] s (default 1e-5)\n"
                 "  --warmup N  sub-steps before the measured one, 0..10000 (default 60); see the source\n"
                 "  --help      this text\n\n"
                 "exit codes: 0 done, 1 the plant failed or a record was incomplete, 2 bad arguments\n");
}



int bad_arg(const std::string& why) {
    std::fprintf(stderr, "dyn-probe: %s (see --help)\n", why.c_str());
    return kExitUsage;
}

std::string num(double v) {
    if (!std::isfinite(v)) return "null";
    char buf[40];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
}

template <size_t N>
std::string list(const std::array<double, N>& a) {
    std::string s = "[";
    for (size_t i = 0; i < N; ++i) s += (i ? ", " : "") + num(a[i]);
    return s + "]";
}

// Generalized coordinates and velocities as the firmware model orders them.
void generalized(const plant::Plant& p, std::array<double, 9>& q, std::array<double, 9>& qd) {
    const plant::BodyState b = p.body(0);
    const auto jq = p.joint_q_rad();
    const auto jqd = p.joint_qd_rad_s();
    q = {b.x_m, b.z_m, b.pitch_rad};
    qd = {b.vx_m_s, b.vz_m_s, b.wy_rad_s};
    for (size_t j = 0; j < 6; ++j) {
        q[3 + j] = jq[j];
        qd[3 + j] = jqd[j];
    }
}

double max_fz(const plant::Plant& p) { return std::max(p.foot_wrench(0).fz_n, p.foot_wrench(1).fz_n); }

}  // namespace

int main(int argc, char** argv) {
    double dt = 1.0e-5;
    long warmup = 60;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--help" || a == "-h") {
            usage(stdout);
            return 0;
        }
        if (a != "--dt" && a != "--warmup") return bad_arg("unknown argument '" + a + "'");
        if (i + 1 >= argc) return bad_arg(a + " needs a value");
        const char* v = argv[++i];
        if (a == "--dt") {
            if (!cli::parse_double(v, dt) || !(dt > 0.0) || dt > 1.0e-3)
                return bad_arg("--dt needs seconds in (0, 1e-3], got '" + std::string(v) + "'");
        } else if (!cli::parse_long(v, warmup) || warmup < 0 || warmup > 10000) {
            return bad_arg("--warmup needs an integer in [0, 10000], got '" + std::string(v) + "'");
        }
    }

    plant::Config cfg;
    cfg.start_on_ground = false;
    cfg.joint_limits = false;
    cfg.base_z0_m = 2.0;   // the records place the robot; this only has to be valid
    cfg.physics_dt_s = dt;
    cfg.substeps = 1;

    try {
        plant::Plant p(cfg);
        for (;;) {
            std::array<double, kRecord> r{};
            size_t n = 0;
            while (n < r.size() && std::scanf("%lf", &r[n]) == 1) ++n;
            if (n == 0) break;
            if (n < r.size()) {
                std::fprintf(stderr, "dyn-probe: incomplete record (%zu of %d numbers)\n", n, kRecord);
                return 1;
            }
            std::array<double, 6> q{}, qd{}, tau{};
            for (size_t j = 0; j < 6; ++j) {
                q[j] = r[3 + j];
                qd[j] = r[12 + j];
                tau[j] = r[18 + j];
            }
            p.set_state(r[0], r[1], r[2], q, qd, r[9], r[10], r[11]);
            std::string bodies = "[";
            for (int i = 0; i < plant::kNumBodies; ++i) {
                const plant::BodyState b = p.body(i);
                bodies += (i ? ", " : "") + list(std::array<double, 6>{b.x_m, b.z_m, b.pitch_rad, b.vx_m_s,
                                                                       b.vz_m_s, b.wy_rad_s});
            }
            bodies += "]";

            p.set_joint_torques(tau);
            double fz = 0.0;
            for (long k = 0; k < warmup; ++k) {
                p.step();
                fz = std::max(fz, max_fz(p));
            }
            std::array<double, 9> q0{}, qd0{}, q1{}, qd1{}, qdd{};
            generalized(p, q0, qd0);
            p.step();
            fz = std::max(fz, max_fz(p));
            generalized(p, q1, qd1);
            for (size_t i = 0; i < 9; ++i) qdd[i] = (qd1[i] - qd0[i]) / dt;
            std::printf("{\"bodies\": %s, \"q\": %s, \"qd\": %s, \"qdd\": %s, \"fz_max\": %s}\n", bodies.c_str(),
                        list(q0).c_str(), list(qd0).c_str(), list(qdd).c_str(), num(fz).c_str());
        }
        if (!std::feof(stdin)) {
            std::fprintf(stderr, "dyn-probe: unreadable input\n");
            return 1;
        }
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "dyn-probe: %s\n", e.what());
        return 1;
    }
}
