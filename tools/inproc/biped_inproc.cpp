// biped-inproc: the in-process runner. The controller's node logic and core
// (the very objects inside biped-fw) and the plant session (the very code
// inside biped-sim) exchange the *encoded* frames through memory, in the
// same lockstep order as on the bus, so a run gives the same truth.csv as
// a SocketCAN session. Used for fast sweeps and closed-loop tests.
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "devices/plant_session.hpp"

extern "C" {
#include "fw_app.h"
#include "fw_options.h"
}

namespace {

constexpr const char* kProg = "biped-inproc";

class BusLog {
public:
    // candump -L format; timestamps are simulated time (cycle k at k ms,
    // frames 1 us apart) because no wall clock exists in here.
    explicit BusLog(const std::string& path) {
        if (path.empty()) return;
        f_ = std::fopen(path.c_str(), "w");
        if (!f_) throw std::runtime_error("cannot write " + path);
    }
    ~BusLog() {
        if (f_) std::fclose(f_);
    }
    void log(long long cycle, uint32_t id, uint8_t len, const uint8_t* data) {
        if (!f_) return;
        // Formatted by hand: printf per byte cost more than the controller.
        static const char kHex[] = "0123456789ABCDEF";
        const long long us = cycle * 1000 + (slot_++);
        char line[192];
        int n = std::snprintf(line, sizeof line, "(%lld.%06lld) vcan0 %03X##1", us / 1000000, us % 1000000, id);
        for (uint8_t i = 0; i < len && n + 3 < static_cast<int>(sizeof line); ++i) {
            line[n++] = kHex[data[i] >> 4];
            line[n++] = kHex[data[i] & 0xF];
        }
        line[n++] = '\n';
        std::fwrite(line, 1, static_cast<size_t>(n), f_);
    }
    void next_cycle() { slot_ = 0; }

private:
    std::FILE* f_ = nullptr;
    long long slot_ = 0;
};

devices::Frame to_device(const fw_frame_t& f) {
    devices::Frame d;
    d.id = f.id;
    d.len = f.len;
    std::memcpy(d.data, f.data, f.len);
    return d;
}

fw_frame_t to_fw(const devices::Frame& d) {
    fw_frame_t f;
    std::memset(&f, 0, sizeof(f));
    f.id = d.id;
    f.len = d.len;
    std::memcpy(f.data, d.data, d.len);
    return f;
}

// Debugging aid: what the controller thought, cycle by cycle, next to
// truth.csv. It reads the node's state directly, which only the in-process
// runner can; nothing in it travels on the bus.
class Trace {
public:
    explicit Trace(const std::string& path) {
        if (path.empty()) return;
        f_ = std::fopen(path.c_str(), "w");
        if (!f_) throw std::runtime_error("cannot write " + path + ": " + std::strerror(errno));
        std::fprintf(f_, "cycle,state,segment,support,est_x,est_z,est_pitch,est_vx,est_vz,est_wy,"
                         "a0_x,a0_z,a0_pitch,facc_l_x,facc_l_z,facc_l_pitch,facc_r_x,facc_r_z,facc_r_pitch,"
                         "wc_fx,wc_fz,wc_my,flags,zmp_rel,zmp_valid,tau_hip_l,tau_knee_l,tau_ankle_l,"
                         "tau_hip_r,tau_knee_r,tau_ankle_r\n");
    }
    ~Trace() {
        if (f_) std::fclose(f_);
    }
    void row(long long k, const fw_app_t& app) {
        if (!f_) return;
        const est_output_t* e = est_output(&app.est);
        const walk_out_t& o = app.walk_out;
        std::fprintf(f_, "%lld,%d,%d,%u,%.5f,%.5f,%.5f,%.4f,%.4f,%.4f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,"
                         "%.3f,%.3f,%.3f,%u,%.4f,%d,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f\n",
                     k, (int)app.state, app.state == FW_STATE_WALK ? app.ref.segment : -1, e->support,
                     (double)e->base_x_m, (double)e->base_z_m, (double)e->pitch_rad, (double)e->vx_m_s,
                     (double)e->vz_m_s, (double)e->wy_rad_s, (double)o.base_acc_cmd[0], (double)o.base_acc_cmd[1],
                     (double)o.base_acc_cmd[2], (double)o.foot_acc_cmd[0][0], (double)o.foot_acc_cmd[0][1],
                     (double)o.foot_acc_cmd[0][2], (double)o.foot_acc_cmd[1][0], (double)o.foot_acc_cmd[1][1],
                     (double)o.foot_acc_cmd[1][2], (double)o.support_wrench.fx_n, (double)o.support_wrench.fz_n,
                     (double)o.support_wrench.my_nm, o.flags, (double)app.zmp_rel_m, app.zmp.valid,
                     (double)app.tau_cmd.tau_nm[0], (double)app.tau_cmd.tau_nm[1], (double)app.tau_cmd.tau_nm[2],
                     (double)app.tau_cmd.tau_nm[3], (double)app.tau_cmd.tau_nm[4], (double)app.tau_cmd.tau_nm[5]);
    }

private:
    std::FILE* f_ = nullptr;
};

void usage(std::FILE* out) {
    std::fprintf(out,
                 "usage: biped-inproc --out DIR [options]\n"
                 "Controller and plant in one process, exchanging encoded CAN frames in memory.\n\n"
                 "%s"
                 "  --bus-log FILE        also write the frames as a candump -L log (simulated time)\n"
                 "  --trace FILE          the walking controller's internals per cycle as CSV (in-process only:\n"
                 "                        estimate, commanded accelerations, support wrench, flags, torques)\n"
                 "  --no-autostart        the controller stays in STANDBY (zero torque)\n"
                 "  --quiet               no progress on stderr\n"
                 "%s"
                 "  --help                this text\n\n"
                 "exit codes: 0 session complete, 1 file error, 2 bad arguments\n",
                 devices::session_options_help(), fw_options_help);
}

}  // namespace

int main(int argc, char** argv) {
    devices::SessionOptions opt;
    std::string bus_log_path;
    std::string trace_path;
    bool autostart = true;
    fw_config_t cfg;
    fw_config_default(&cfg);
    const int rc = devices::parse_session_args(
        kProg, argc, argv, opt,
        [&](int n, char** v, int& i, std::string& err) {
            const std::string a = v[i];
            if (a == "--no-autostart") {
                autostart = false;
                return 1;
            }
            char msg[160] = "";
            const int r = fw_options_apply(&cfg, v[i], i + 1 < n ? v[i + 1] : nullptr, msg, sizeof(msg));
            if (r != 0) {
                if (r < 0) {
                    err = msg;
                    return -1;
                }
                ++i;
                return 1;
            }
            if (a == "--trace" && i + 1 < n) {
                trace_path = v[++i];
                return 1;
            }
            if (a != "--bus-log" || i + 1 >= n) return 0;
            bus_log_path = v[++i];
            return 1;
        },
        usage);
    if (rc >= 0) return rc;
    try {
        devices::PlantSession session(opt);
        BusLog bus(bus_log_path);
        Trace trace(trace_path);
        cfg.autostart = autostart;
        static fw_app_t app;
        fw_app_init(&app, &cfg);

        const auto t0 = std::chrono::steady_clock::now();
        std::vector<devices::Frame> from_plant;
        fw_frame_t sync;
        fw_frame_t out[8];
        for (long long k = 0; !session.done(); ++k) {
            bus.next_cycle();
            fw_app_begin_cycle(&app, &sync);
            bus.log(k, sync.id, sync.len, sync.data);
            from_plant.clear();
            session.on_frame(to_device(sync), from_plant);
            for (const devices::Frame& d : from_plant) {
                bus.log(k, d.id, d.len, d.data);
                const fw_frame_t f = to_fw(d);
                fw_app_rx(&app, &f);
            }
            const size_t n = fw_app_end_cycle(&app, out, sizeof(out) / sizeof(out[0]));
            for (size_t i = 0; i < n; ++i) {
                bus.log(k, out[i].id, out[i].len, out[i].data);
                from_plant.clear();
                session.on_frame(to_device(out[i]), from_plant);
            }
            trace.row(k, app);
            if (!opt.quiet && k % 1000 == 999) std::fprintf(stderr, "biped-inproc: t=%.1f s\n", (k + 1) * 1e-3);
        }
        const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        session.write_report(wall_s, "inprocess");
        std::FILE* fw = std::fopen((opt.out_dir + "/fw.json").c_str(), "w");
        if (fw) {
            char members[512];
            fw_app_format_stats(&app, members, sizeof(members));
            std::fprintf(fw, "{%s}\n", members);
            std::fclose(fw);
        }
        return 0;
    } catch (const std::invalid_argument& e) {
        // An impossible parameter is a bad argument, not a crash.
        std::fprintf(stderr, "%s: %s\n", kProg, e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "biped-inproc: %s\n", e.what());
        return 1;
    }
}
