// biped-inproc: the in-process runner. The controller's node logic and core
// (the very objects inside biped-fw) and the plant session (the very code
// inside biped-sim) exchange the *encoded* frames through memory, in the
// same lockstep order as on the bus, so a run gives the same truth.csv as
// a SocketCAN session. Used for fast sweeps and closed-loop tests.
#include <csignal>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <memory>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli_numbers.hpp"
#include "devices/plant_session.hpp"
#include "range_audit.hpp"

extern "C" {
#include "biped_limits.h"
#include "fault_layer.h"
#include "fw_app.h"
#include "fw_loop.h"
#include "fw_options.h"
#include "fw_params.h"
}

namespace {

constexpr const char* kProg = "biped-inproc";

// SIGINT or SIGTERM ends the run after the cycle in progress, and the
// reports are written as at the end: every file ends on a whole line.
volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

// As biped-fw in lockstep: every device silent for twice the watchdog's
// cycles ends the run (FW_EXIT_DEVICES_LOST), so that a fault plan that
// starves the node ends the same on both transports.
bool g_devices_lost = false;

devices::Frame to_device(const bus_frame_t& f) {
    devices::Frame d;
    d.id = f.id;
    d.len = f.len;
    std::memcpy(d.data, f.data, f.len);
    return d;
}

bus_frame_t to_fw(const devices::Frame& d) {
    bus_frame_t f;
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
                         "tau_hip_r,tau_knee_r,tau_ankle_r,ref_x,xi,xi_ref,cop_cmd,xi_err,xi_err_land,step_delta,"
                         "foothold_l,foothold_r,ref_foot_l_x,ref_foot_r_x,time_rate,swing_phase,ref_foot_l_z,ref_foot_r_z\n");
    }
    ~Trace() {
        if (f_) std::fclose(f_);
    }
    void row(long long k, const fw_app_t& app) {
        if (!f_) return;
        const est_output_t* e = est_output(&app.est);
        const walk_out_t& o = app.walk_out;
        std::fprintf(f_, "%lld,%d,%d,%u,%.5f,%.5f,%.5f,%.4f,%.4f,%.4f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,"
                         "%.3f,%.3f,%.3f,%u,%.4f,%d,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,"
                         "%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.4f,%.4f,%.5f,%.5f\n",
                     k, (int)app.state, app.state == FW_STATE_WALK ? app.ref.segment : -1, e->support,
                     (double)e->base_x_m, (double)e->base_z_m, (double)e->pitch_rad, (double)e->vx_m_s,
                     (double)e->vz_m_s, (double)e->wy_rad_s, (double)o.base_acc_cmd[0], (double)o.base_acc_cmd[1],
                     (double)o.base_acc_cmd[2], (double)o.foot_acc_cmd[0][0], (double)o.foot_acc_cmd[0][1],
                     (double)o.foot_acc_cmd[0][2], (double)o.foot_acc_cmd[1][0], (double)o.foot_acc_cmd[1][1],
                     (double)o.foot_acc_cmd[1][2], (double)o.support_wrench.fx_n, (double)o.support_wrench.fz_n,
                     (double)o.support_wrench.my_nm, o.flags, (double)app.zmp_rel_m, app.zmp.valid,
                     (double)app.tau_cmd.tau_nm[0], (double)app.tau_cmd.tau_nm[1], (double)app.tau_cmd.tau_nm[2],
                     (double)app.tau_cmd.tau_nm[3], (double)app.tau_cmd.tau_nm[4], (double)app.tau_cmd.tau_nm[5],
                     (double)app.ref.base.x_m, (double)o.dcm.xi_m, (double)o.dcm.xi_ref_m, (double)o.dcm.cop_cmd_m,
                     (double)app.sa.xi_err_m, (double)app.sa.xi_err_land_m, (double)app.sa.delta_m,
                     (double)app.ref.foothold_x_m[0], (double)app.ref.foothold_x_m[1],
                     (double)app.ref.foot[0].x_m, (double)app.ref.foot[1].x_m, (double)app.sa.time_rate,
                     (double)app.sa.phase, (double)app.ref.foot[0].z_m, (double)app.ref.foot[1].z_m);
    }

private:
    std::FILE* f_ = nullptr;
};

void usage(std::FILE* out) {
    std::fprintf(out,
                 "usage: biped-inproc --out DIR [options]\n"
                 "Controller and plant in one process, exchanging encoded CAN frames in memory.\n\n"
                 "%s"
                 "  --trace FILE          the walking controller's internals per cycle as CSV (in-process only:\n"
                 "                        estimate, commanded accelerations, support wrench, flags, torques)\n"
                 "  --range-audit FILE    min, max and mean magnitude of the core's state and outputs over the\n"
                 "                        walking cycles, as CSV (docs/fixed_point.md)\n"
                 "  --scan LIST           pushes of 1, 2, ... N (--scan-max) newtons per item of LIST (on+, on-,\n"
                 "                        off+, off-: compensation, push or pull), each forked from one prefix run\n"
                 "                        up to the push window; a scan stops at its first fall or invalid run.\n"
                 "                        Each run's plant.json (truth.csv unless --no-truth) goes to\n"
                 "                        DIR/<item>/<N>/. Exit 5 if the compensator acted before the push\n"
                 "  --scan-max N          the largest force of a scan, N\n"
                 "  --fault RULE          inject faults between node and plant (repeatable; docs/faults.md):\n"
                 "                        IDS:key=value,... (drop, flip, dup, delay, delay_cycles, reorder,\n"
                 "                        from, to) or flood:n=N,kind=junk|replay,id=ID; counts in DIR/faults.json\n"
                 "  --fault-seed N        the faults' seed (default 1)\n"
                 "  --quiet               no progress on stderr\n",
                 devices::session_options_help());
    fw_config_t defaults;
    fw_config_default(&defaults);
    fw_options_write_help(&defaults, [](void* f, const char* text) { std::fputs(text, static_cast<std::FILE*>(f)); },
                          out);
    std::fprintf(out,
                 "  --help                this text\n\n"
                 "exit codes: 0 session complete, 1 file error, 2 bad arguments, 5 every device went silent\n"
                 "            (SAFE latched, as biped-fw) or (--scan) no common prefix\n");
}


// The path between the node and the plant: straight through, or through
// the fault layer (--fault), the gateway's very code (tools/hil/). What
// reaches the node waits in its receive queue, in order, as on the bus.
class Link {
public:
    explicit Link(devices::PlantSession& session) : session_(session) {}
    fl_layer_t* faults() { return faults_.get(); }
    void enable_faults(uint64_t seed) {
        faults_.reset(new fl_layer_t);
        fl_init(faults_.get(), seed);
        out_plant_.resize(FL_MAX_OUT);
        out_node_.resize(FL_MAX_OUT);
    }
    // A frame the node sent, to the plant; what the plant answers, to the node.
    void to_plant(const bus_frame_t& f) {
        if (!faults_) {
            answers_.clear();
            session_.on_frame(to_device(f), answers_);
            for (const devices::Frame& d : answers_) rx_.push_back(to_fw(d));
            return;
        }
        const size_t n = fl_pass(faults_.get(), FL_TO_PLANT, &f, out_plant_.data(), out_plant_.size());
        for (size_t i = 0; i < n; ++i) {
            const fl_out_t& o = out_plant_[i];
            if (o.dir == FL_TO_NODE) {
                rx_.push_back(o.frame);
                continue;
            }
            answers_.clear();
            session_.on_frame(to_device(o.frame), answers_);
            // Copied: the answers' own passes may not reuse the vector.
            const std::vector<devices::Frame> answers = answers_;
            for (const devices::Frame& d : answers) to_node(to_fw(d));
        }
    }
    // The node's receive: the next frame that reached it, if any.
    bool next(bus_frame_t& f) {
        if (rx_.empty()) return false;
        f = rx_.front();
        rx_.pop_front();
        return true;
    }

private:
    void to_node(const bus_frame_t& f) {
        const size_t n = fl_pass(faults_.get(), FL_TO_NODE, &f, out_node_.data(), out_node_.size());
        for (size_t i = 0; i < n; ++i) {
            // Towards the plant only a SYNC releases frames, and this is none.
            if (out_node_[i].dir == FL_TO_NODE) rx_.push_back(out_node_[i].frame);
        }
    }
    devices::PlantSession& session_;
    std::unique_ptr<fl_layer_t> faults_;
    std::vector<fl_out_t> out_plant_, out_node_;
    std::vector<devices::Frame> answers_;
    std::deque<bus_frame_t> rx_;
};

// The in-process host of fw_loop: the link in memory, a clock that moves
// only when the node waits for a frame that cannot come, and per cycle the
// trace, the range audit, the progress and the session's end.
struct InprocPort {
    devices::PlantSession& session;
    Link& link;
    Trace* trace;
    audit::RangeAudit* ranges;
    bool quiet;
    int64_t clock_us = 0;

    static int send(void* ctx, const bus_frame_t* f) {
        static_cast<InprocPort*>(ctx)->link.to_plant(*f);
        return 0;
    }
    static int recv(void* ctx, bus_frame_t* f, int64_t deadline_us) {
        InprocPort* p = static_cast<InprocPort*>(ctx);
        if (p->link.next(*f)) return 1;
        p->clock_us = std::max(p->clock_us, deadline_us);
        return 0;
    }
    static int64_t now_us(void* ctx) { return static_cast<InprocPort*>(ctx)->clock_us; }
    static int idle(void* ctx, const fw_loop_t* loop) {
        InprocPort* p = static_cast<InprocPort*>(ctx);
        const long long k = loop->k;
        p->trace->row(k, *loop->app);
        const bool lost = fw_app_silent_cycles(loop->app) >= fw_loop_lost_after(loop);
        if (!lost) p->ranges->observe(*loop->app, !p->session.plant().fall().fell && p->session.plant().validity().valid());
        if (!p->quiet && k % 1000 == 999)
            std::fprintf(stderr, "biped-inproc: t=%.1f s\n", (static_cast<double>(k) + 1.0) * BIPED_CONTROL_PERIOD_S);
        return p->session.done() || g_stop ? FW_LOOP_STOP : FW_LOOP_GO;
    }
    fw_port_t port() { return fw_port_t{this, send, recv, now_us, idle, nullptr}; }
};

// Cycles from the loop's next until the session is done or cycle `stop`
// is next: the loop's exit code.
int run_cycles(fw_loop_t& loop, long long stop) {
    loop.opts.cycles = stop;
    const int rc = fw_loop_run(&loop);
    if (rc == FW_EXIT_DEVICES_LOST) {
        std::fprintf(stderr, "%s: every device silent for %u cycles (cycle %lld): SAFE latched after %u, "
                             "exiting\n", kProg, fw_loop_lost_after(&loop), static_cast<long long>(loop.k - 1),
                     loop.app->params.watchdog_cycles);
        g_devices_lost = true;
    }
    return rc;
}

void write_reports(const devices::PlantSession& session, const fw_app_t& app, Link& link,
                   const std::string& out_dir, double wall_s) {
    session.write_report(wall_s, "inprocess");
    if (link.faults()) {
        static char members[8192];
        std::FILE* f = std::fopen((out_dir + "/faults.json").c_str(), "w");
        if (f && fl_format_stats(link.faults(), members, sizeof(members)) == 0) std::fprintf(f, "{%s}\n", members);
        if (f) std::fclose(f);
    }
    std::FILE* fw = std::fopen((out_dir + "/fw.json").c_str(), "w");
    if (fw) {
        char members[512];
        static char params[8192];
        fw_config_t defaults;
        fw_options_defaults(&defaults);
        fw_app_format_stats(&app, members, sizeof(members));
        fw_params_format_changed(&app.params, &defaults, params, sizeof(params));
        std::fprintf(fw, "{%s, %s}\n", members, params);
        std::fclose(fw);
    }
}

// --scan: pushes of 1, 2, ... N newtons, each forked from one unpushed prefix
// ending just before the push window: nothing before it depends on the force,
// so each run is its plain run to the byte (tests/test_sweep.py).
struct Scan {
    bool comp = true;
    int sign = 1;
};

constexpr int kExitScanFell = 10;        // a scan's run: the robot fell
constexpr int kExitScanInvalid = 11;     // ... or left the plant's model
constexpr int kExitNotShareable = 5;     // the compensator acted before the push: no common prefix

int run_scan_child(InprocPort& port, fw_loop_t& loop, const Scan& scan, int force_n, const std::string& dir) {
    devices::PlantSession& session = port.session;
    session.move_outputs(dir);
    session.set_push_force(scan.sign * force_n);
    loop.app->params.comp.enabled = scan.comp ? 1 : 0;
    Trace no_trace("");
    audit::RangeAudit no_audit("");
    port.trace = &no_trace;
    port.ranges = &no_audit;
    port.quiet = true;
    const auto t0 = std::chrono::steady_clock::now();
    run_cycles(loop, -1);
    write_reports(session, *loop.app, port.link, dir,
                  std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    session.flush();
    // A fall ends the scan whatever the model said before it (a collapsing
    // robot crashes its stops); a run that stood but left the model is no
    // survival either, and ends it too.
    if (session.plant().fall().fell) return kExitScanFell;
    return session.plant().validity().valid() ? 0 : kExitScanInvalid;
}

// One scan: forces 1..max_n until the first fall or invalid run. Each run's
// plant.json lands in OUT/<on|off><+|->/<force>/.
int run_scan(InprocPort& port, fw_loop_t& loop, const Scan& scan, int max_n, const std::string& out_dir) {
    devices::PlantSession& session = port.session;
    const std::string scan_dir = out_dir + "/" + (scan.comp ? "on" : "off") + (scan.sign > 0 ? "+" : "-");
    mkdir(scan_dir.c_str(), 0777);
    for (int f = 1; f <= max_n; ++f) {
        const std::string dir = scan_dir + "/" + std::to_string(f);
        mkdir(dir.c_str(), 0777);
        session.flush();
        std::fflush(nullptr);
        const pid_t pid = fork();
        if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
        if (pid == 0) {
            int rc = 1;
            try {
                rc = run_scan_child(port, loop, scan, f, dir);
            } catch (const std::exception& e) {
                std::fprintf(stderr, "%s: %s\n", kProg, e.what());
            }
            std::fflush(nullptr);
            _exit(rc);
        }
        int status = 0;
        if (waitpid(pid, &status, 0) < 0 || !WIFEXITED(status))
            throw std::runtime_error("a scan run died (force " + std::to_string(f) + " N)");
        const int rc = WEXITSTATUS(status);
        if (rc == kExitScanFell || rc == kExitScanInvalid) return 0;
        if (rc != 0) throw std::runtime_error("a scan run failed (force " + std::to_string(f) + " N)");
    }
    return 0;
}

// "on+,off-,...": compensation and direction of each scan.
bool parse_scans(const std::string& text, std::vector<Scan>& scans) {
    size_t pos = 0;
    while (pos <= text.size()) {
        const size_t comma = text.find(',', pos);
        const std::string item = text.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
        Scan s;
        if (item == "on+" || item == "on-" || item == "off+" || item == "off-") {
            s.comp = item[1] == 'n';
            s.sign = item.back() == '+' ? 1 : -1;
        } else {
            return false;
        }
        scans.push_back(s);
        if (comma == std::string::npos) break;
        pos = comma + 1;
    }
    return !scans.empty();
}

// The runner's own options, beside the plant's and the controller's.
struct RunnerOptions {
    std::string trace_path, audit_path;
    std::vector<Scan> scans;
    int scan_max_n = 0;
    std::vector<std::string> fault_rules;
    unsigned long long fault_seed = 1;
    fw_config_t cfg;
    fl_layer_t probe;   // every --fault so far, so that a bad rule (or one too many) is a bad argument

    RunnerOptions() {
        fw_config_default(&cfg);
        fl_init(&probe, 0);
    }
};

// --fault RULE, --fault-seed N: 1 taken, 0 not these, -1 a bad value.
int parse_fault_option(RunnerOptions& o, int n, char** v, int& i, std::string& err) {
    const std::string a = v[i];
    if (a != "--fault" && a != "--fault-seed") return 0;
    if (i + 1 >= n) {
        err = a + " needs a value";
        return -1;
    }
    const std::string value = v[++i];
    if (a == "--fault") {
        char msg[200];
        if (fl_add_rule(&o.probe, value.c_str(), msg, sizeof(msg)) != 0) {
            err = std::string("--fault: ") + msg;
            return -1;
        }
        o.fault_rules.push_back(value);
        return 1;
    }
    long seed = 0;
    if (!cli::parse_long(value.c_str(), seed) || seed < 0) {
        err = "--fault-seed needs an integer >= 0, got '" + value + "'";
        return -1;
    }
    o.fault_seed = static_cast<unsigned long long>(seed);
    return 1;
}

// --scan LIST, --scan-max N.
int parse_scan_option(RunnerOptions& o, int n, char** v, int& i, std::string& err) {
    const std::string a = v[i];
    if (a != "--scan" && a != "--scan-max") return 0;
    if (i + 1 >= n) {
        err = a + " needs a value";
        return -1;
    }
    const std::string value = v[++i];
    if (a == "--scan" && !parse_scans(value, o.scans)) {
        err = "--scan needs a list of on+, on-, off+, off-, got '" + value + "'";
        return -1;
    }
    long m = 0;
    if (a == "--scan-max" && (!cli::parse_long(value.c_str(), m) || m < 1 || m > 1000)) {
        err = "--scan-max needs an integer 1..1000, got '" + value + "'";
        return -1;
    }
    if (a == "--scan-max") o.scan_max_n = static_cast<int>(m);
    return 1;
}

// Every option that is not the plant's: the controller's (fw_options,
// their one home), then the runner's own.
int parse_runner_option(RunnerOptions& o, int n, char** v, int& i, std::string& err) {
    const std::string a = v[i];
    char msg[160] = "";
    const int r = fw_options_apply(&o.cfg, v[i], i + 1 < n ? v[i + 1] : nullptr, msg, sizeof(msg));
    if (r < 0) err = msg;
    if (r != 0) {
        i += r - 1;
        return r < 0 ? -1 : 1;
    }
    int taken = parse_fault_option(o, n, v, i, err);
    if (taken == 0) taken = parse_scan_option(o, n, v, i, err);
    if (taken != 0) return taken;
    if ((a != "--trace" && a != "--range-audit") || i + 1 >= n) return 0;
    (a == "--trace" ? o.trace_path : o.audit_path) = v[++i];
    return 1;
}

}  // namespace

int main(int argc, char** argv) {
    devices::SessionOptions opt;
    static RunnerOptions ro;
    const int rc = devices::parse_session_args(
        kProg, argc, argv, opt,
        [&](int n, char** v, int& i, std::string& err) { return parse_runner_option(ro, n, v, i, err); },
        usage);
    if (rc >= 0) return rc;
    char foot_err[160];
    if (fw_options_finish(&ro.cfg, foot_err, sizeof(foot_err)) != 0) {
        std::fprintf(stderr, "%s: %s\n", kProg, foot_err);
        return 2;
    }
    if (!ro.scans.empty() &&
        (ro.scan_max_n == 0 || !opt.bus_log.empty() || !ro.trace_path.empty() || !ro.audit_path.empty())) {
        std::fprintf(stderr, "%s: --scan needs --scan-max N and takes no --bus-log, --trace or --range-audit "
                             "(see --help)\n",
                     kProg);
        return 2;
    }
    try {
        devices::PlantSession session(opt);
        Trace trace(ro.trace_path);
        audit::RangeAudit ranges(ro.audit_path);
        static fw_app_t app;
        if (!ro.scans.empty()) ro.cfg.comp.enabled = 1;   // the prefix must show whether the compensator acts
        fw_app_init(&app, &ro.cfg);
        Link link(session);
        if (!ro.fault_rules.empty()) {
            link.enable_faults(ro.fault_seed);
            char msg[200];
            for (const std::string& r : ro.fault_rules)
                if (fl_add_rule(link.faults(), r.c_str(), msg, sizeof(msg)) != 0)
                    throw std::invalid_argument(std::string("--fault: ") + msg);
        }
        InprocPort port{session, link, &trace, &ranges, opt.quiet};
        const fw_port_t fw_port = port.port();
        fw_loop_opts_t lo;
        fw_loop_opts_default(&lo);
        fw_loop_t loop;
        fw_loop_init(&loop, &app, &fw_port, &lo);

        std::signal(SIGINT, on_signal);
        std::signal(SIGTERM, on_signal);
        const auto t0 = std::chrono::steady_clock::now();
        if (!ro.scans.empty()) {
            // The cycles before the push window, the plant's own rule.
            const long long fork_k = static_cast<long long>(plant::push_window(opt.plant).first_cycle);
            run_cycles(loop, fork_k);
            if (app.zc.mode != ZC_IDLE || app.zc.dz_m != QR(0.0f) || app.zc.dzd_m_s != QR(0.0f)) {
                std::fprintf(stderr, "%s: the compensator acted before the push: the runs share no prefix\n", kProg);
                return kExitNotShareable;
            }
            for (const Scan& s : ro.scans) run_scan(port, loop, s, ro.scan_max_n, opt.out_dir);
            return 0;
        }
        run_cycles(loop, -1);
        ranges.write();
        if (g_stop) session.set_exit_reason("signal");
        write_reports(session, app, link, opt.out_dir,
                      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        return g_devices_lost ? FW_EXIT_DEVICES_LOST : 0;
    } catch (const std::invalid_argument& e) {
        // An impossible parameter is a bad argument, not a crash.
        std::fprintf(stderr, "%s: %s\n", kProg, e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "biped-inproc: %s\n", e.what());
        return 1;
    }
}
