// biped-sim: the plant and its devices on SocketCAN.
//
// It answers the controller's SYNCs (docs/protocol.md, "The cycle") until the session's
// last cycle, then writes plant.json. The wall clock is read only to report
// speed and to give up on a silent bus.
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <string>

#include "devices/plant_session.hpp"

namespace {

constexpr const char* kProg = "biped-sim";

constexpr int kExitUsage = 2;
constexpr int kExitNoCan = 3;
constexpr int kExitIdle = 4;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

class CanSocket {
public:
    // Returns an empty string on success, else the one-line reason and fix.
    std::string open(const std::string& iface) {
        fd_ = socket(PF_CAN, SOCK_RAW, CAN_RAW);
        if (fd_ < 0) {
            return std::string("this kernel has no SocketCAN (") + std::strerror(errno) +
                   "); fix: run through the VM runner, '.venv/bin/biped-hil run --transport socketcan'";
        }
        ifreq ifr{};
        std::snprintf(ifr.ifr_name, sizeof(ifr.ifr_name), "%s", iface.c_str());
        if (ioctl(fd_, SIOCGIFINDEX, &ifr) < 0) {
            return "CAN interface '" + iface + "' does not exist; fix: 'make vcan', or the VM runner "
                   "'.venv/bin/biped-hil run --transport socketcan'";
        }
        const int ifindex = ifr.ifr_ifindex;
        if (ioctl(fd_, SIOCGIFMTU, &ifr) < 0 || ifr.ifr_mtu != static_cast<int>(CANFD_MTU)) {
            return "interface '" + iface + "' is not CAN FD; fix: 'ip link set " + iface +
                   " mtu 72' ('make vcan' does it)";
        }
        const int on = 1;
        // In real time a plant slower than the cycle (the emulated VM) builds a
        // backlog; a deep queue keeps it from dropping the SYNCs that end the
        // session. FORCE works as root, else net.core.rmem_max caps the option.
        const int rcvbuf = 8 << 20;
        if (setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &rcvbuf, sizeof(rcvbuf)) < 0) {
            setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof(rcvbuf));
        }
        sockaddr_can addr{};
        addr.can_family = AF_CAN;
        addr.can_ifindex = ifindex;
        if (setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof(on)) < 0 ||
            bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) < 0) {
            return "cannot bind to '" + iface + "': " + std::strerror(errno);
        }
        return "";
    }
    ~CanSocket() {
        if (fd_ >= 0) ::close(fd_);
    }

    // 1 frame read, 0 timeout, -1 error.
    int read(devices::Frame& f, int timeout_ms) {
        pollfd pfd{fd_, POLLIN, 0};
        const int r = poll(&pfd, 1, timeout_ms);
        if (r <= 0) return (r < 0 && errno != EINTR) ? -1 : 0;
        canfd_frame cf{};
        const ssize_t n = ::read(fd_, &cf, sizeof(cf));
        if (n != static_cast<ssize_t>(CANFD_MTU) && n != static_cast<ssize_t>(CAN_MTU)) return -1;
        // Extended and remote frames are not on this bus: pass them on
        // under an ID no device consumes, so they are counted and ignored.
        f.id = (cf.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) ? 0xFFFFFFFFu
                                                                           : (cf.can_id & CAN_SFF_MASK);
        f.len = cf.len > 64 ? 64 : cf.len;
        std::memcpy(f.data, cf.data, f.len);
        return 1;
    }

    bool write(const devices::Frame& f) {
        canfd_frame cf{};
        cf.can_id = f.id;
        cf.len = f.len;
        cf.flags = CANFD_BRS;
        std::memcpy(cf.data, f.data, f.len);
        for (;;) {
            const ssize_t n = ::write(fd_, &cf, CANFD_MTU);
            if (n == static_cast<ssize_t>(CANFD_MTU)) return true;
            if (n < 0 && (errno == ENOBUFS || errno == EAGAIN || errno == EINTR)) {
                usleep(50);
                continue;
            }
            return false;
        }
    }

private:
    int fd_ = -1;
};

void usage(std::FILE* out) {
    std::fprintf(out,
                 "usage: biped-sim --out DIR [options]\n"
                 "The biped plant (ODE) playing the robot's drives, foot F/T sensors and IMU on SocketCAN.\n"
                 "It steps one 1 ms control period per SYNC from biped-fw (lockstep).\n\n"
                 "  --iface NAME          CAN FD interface (default vcan0)\n"
                 "  --record-iface NAME   the interface bus.log names (default --iface): the node's bus when\n"
                 "                        the plant sits behind the fault gateway (biped-gateway)\n"
                 "%s"
                 "  --idle-timeout-s S    give up when no SYNC arrives for S s of wall time (default 30)\n"
                 "  --quiet               no progress on stderr\n"
                 "  --help                this text\n\n"
                 "exit codes: 0 session complete, 1 bus I/O or file error, 2 bad arguments,\n"
                 "            3 no usable CAN interface, 4 the bus went silent\n",
                 devices::session_options_help());
}

// The command line beyond the session's own options (plant_session.hpp).
struct SimOptions {
    devices::SessionOptions session;
    std::string iface = "vcan0", record_iface;
    double idle_timeout_s = 30.0;
};

// -1: parsed; otherwise the exit code (0 after --help).
int parse_args(int argc, char** argv, SimOptions& o) {
    const int rc = devices::parse_session_args(
        kProg, argc, argv, o.session,
        [&](int n, char** v, int& i, std::string& err) {
            const std::string a = v[i];
            if ((a != "--iface" && a != "--record-iface" && a != "--idle-timeout-s") || i + 1 >= n) return 0;
            if (a == "--iface" || a == "--record-iface") {
                (a == "--iface" ? o.iface : o.record_iface) = v[++i];
                return 1;
            }
            char* end = nullptr;
            o.idle_timeout_s = std::strtod(v[++i], &end);
            if (*end != '\0' || !(o.idle_timeout_s > 0.0)) {
                err = "--idle-timeout-s needs seconds > 0";
                return -1;
            }
            return 1;
        },
        usage);
    o.session.bus_iface = o.record_iface.empty() ? o.iface : o.record_iface;
    return rc;
}

using Clock = std::chrono::steady_clock;

double seconds_between(Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
}

// Answers the bus until the session's last cycle is recorded, a signal, a
// bus error or a silent bus. Returns the exit code; *wall_s is the time
// from the first SYNC on (speed is not reported from start-up).
int serve(CanSocket& bus, devices::PlantSession& session, const SimOptions& o, double* wall_s) {
    // After the last cycle, the controller's last outputs for the record;
    // a controller that sends none is not waited for long.
    constexpr double kRecordWaitS = 1.0;
    auto t0 = Clock::now(), last_rx = t0;
    bool started = false;
    std::vector<devices::Frame> out;
    long long next_progress = 1000;
    int rc = 0;
    while (rc == 0 && !(session.done() && session.record_complete()) && !g_stop) {
        devices::Frame f;
        const int r = bus.read(f, 100);
        const auto now = Clock::now();
        if (r < 0) {
            std::fprintf(stderr, "%s: bus read error: %s\n", kProg, std::strerror(errno));
            rc = 1;
        } else if (r == 0 && session.done() && seconds_between(last_rx, now) > kRecordWaitS) {
            break;
        } else if (r == 0 && seconds_between(last_rx, now) > o.idle_timeout_s) {
            std::fprintf(stderr, "%s: no SYNC for %.0f s; the drives cut their torque; is biped-fw running on %s?\n",
                         kProg, o.idle_timeout_s, o.iface.c_str());
            session.on_bus_silent();
            rc = kExitIdle;
        } else if (r == 1) {
            last_rx = now;
            if (!started && f.id == 0x080u) {
                started = true;
                t0 = now;
            }
            out.clear();
            session.on_frame(f, out);
            for (const devices::Frame& fo : out) {
                if (!bus.write(fo)) {
                    std::fprintf(stderr, "%s: bus write error: %s\n", kProg, std::strerror(errno));
                    rc = 1;
                    break;
                }
            }
            if (!o.session.quiet && session.devices().has_cycle() &&
                session.devices().last_cycle() + 1 >= next_progress) {
                std::fprintf(stderr, "%s: t=%.1f s\n", kProg, session.plant().time_s());
                next_progress += 1000;
            }
        }
    }
    *wall_s = seconds_between(t0, Clock::now());
    return rc;
}

}  // namespace

int main(int argc, char** argv) {
    SimOptions o;
    const int rc = parse_args(argc, argv, o);
    if (rc >= 0) return rc;

    // Refuse impossible parameters before touching the bus or any file.
    try {
        plant::Plant probe(o.session.plant);
    } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "%s: %s\n", kProg, e.what());
        return kExitUsage;
    }
    CanSocket bus;
    const std::string why = bus.open(o.iface);
    if (!why.empty()) {
        std::fprintf(stderr, "%s: %s\n", kProg, why.c_str());
        return kExitNoCan;
    }
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    try {
        devices::PlantSession session(o.session);
        // Always printed: the harness waits for this line before starting the controller.
        std::fprintf(stderr, "%s: ready on %s, %lld cycles\n", kProg, o.iface.c_str(), o.session.cycles);
        double wall_s = 0.0;
        const int served = serve(bus, session, o, &wall_s);
        if (g_stop) session.set_exit_reason("signal");
        if (served == 1) session.set_exit_reason("bus_error");
        session.write_report(wall_s, "socketcan");
        return served;
    } catch (const std::invalid_argument& e) {
        // An impossible parameter is a bad argument, not a crash.
        std::fprintf(stderr, "%s: %s\n", kProg, e.what());
        return kExitUsage;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "%s: %s\n", kProg, e.what());
        return 1;
    }
}
