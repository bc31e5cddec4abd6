// One plant run as both runners use it: options, the plant with its
// devices, truth.csv and the closing plant.json report. biped-sim puts it
// behind SocketCAN, biped-inproc behind memory; it never knows which.
#pragma once

#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "devices/bus_log.hpp"
#include "devices/robot_devices.hpp"
#include "plant/plant.hpp"

namespace devices {

struct SessionOptions {
    plant::Config plant;
    std::string out_dir;       // truth.csv and plant.json go here
    long long cycles = 10000;  // the session ends after SYNC(cycles-1)
    bool quiet = false;        // no progress on stderr
    bool end_on_fall = false;  // end 0.1 s after a fall (sweeps: the rest is not looked at)
    bool truth = true;         // false: no truth.csv (sweeps that only read plant.json)
    std::string bus_log;       // the session's record of the bus (bus_log.hpp); empty: none
    std::string bus_iface = "vcan0";   // the interface name the record gives

    SessionOptions() {
        plant.push_start_s = 1.8;     // the paper's push window
        plant.push_duration_s = 0.2;
    }
};

// Parses the options both runners share. Returns 1 if argv[i] (and its
// value, advancing i) was one of them, 0 if not, -1 on a bad value (err set).
int parse_session_option(int argc, char** argv, int& i, SessionOptions& opt, std::string& err);
// Text for --help.
const char* session_options_help();

// A runner's own options: 1 consumed argv[i] (advancing i past its value),
// 0 not one of them, -1 a bad value (err set).
using ExtraOption = std::function<int(int argc, char** argv, int& i, std::string& err)>;
// Walks argv: the shared options, --quiet and --help here, the runner's own
// through `extra`. Returns -1 to go on, else the exit code to return (0 after
// --help, 2 after a bad argument, with its one-line message printed).
int parse_session_args(const char* prog, int argc, char** argv, SessionOptions& opt,
                       const ExtraOption& extra, void (*usage)(std::FILE*));

class PlantSession {
public:
    explicit PlantSession(const SessionOptions& opt);  // throws std::runtime_error
    ~PlantSession();
    PlantSession(const PlantSession&) = delete;
    PlantSession& operator=(const PlantSession&) = delete;

    // Feeds one frame; appends what the devices transmit.
    void on_frame(const Frame& frame, std::vector<Frame>& out);
    bool done() const;
    // The record has the controller's outputs of the last cycle too: its
    // FW_STATUS, the last frame it sends in a cycle, came after done().
    bool record_complete() const { return record_complete_; }
    // Continues this session's outputs in another directory: truth.csv so
    // far is copied there and goes on there, plant.json will be written
    // there. For a forked process (biped-inproc --scan).
    void move_outputs(const std::string& out_dir);
    // Everything buffered on disk, so that a fork() duplicates nothing.
    void flush() const;
    void set_push_force(double force_n) { plant_.set_push_force(force_n); }
    // The controller went silent (biped-sim's idle timeout): the drives cut
    // their torque, and plant.json says why the session ended.
    void on_bus_silent() {
        devices_.on_bus_silent();
        exit_reason_ = "no_sync";
    }
    void set_exit_reason(const std::string& why) { exit_reason_ = why; }
    // plant.json: cycles, fall, device counters, speed.
    void write_report(double wall_s, const std::string& transport) const;

    const plant::Plant& plant() const { return plant_; }
    const RobotDevices& devices() const { return devices_; }

private:
    SessionOptions opt_;
    plant::Plant plant_;
    RobotDevices devices_;
    std::FILE* truth_ = nullptr;
    BusLog bus_log_;
    bool record_complete_ = false;
    std::string exit_reason_ = "complete";   // plant.json: complete, no_sync, signal, bus_error
    long long stepped_ = 0;
};

}  // namespace devices
