// Planar biped plant on ODE with the paper's compliant pad (Eq. 14).
//
// Everything in here that touches ODE works in ODE coordinates (X, Y, rotZ);
// every value that leaves this file is in robot coordinates (x, z, pitch).
// The mapping is robot x = ODE X, robot z = ODE Y, robot +y = ODE -Z, so
// pitch = -(rotation about ODE +Z) and a torque about robot +y is applied
// about ODE -Z.
//
// The pad is not an ODE contact: ODE's LCP contacts are rigid and cannot
// express Eq. 14, so the pad forces are evaluated here from the body state at
// the start of each physics sub-step and applied as external forces.
#include "plant/plant.hpp"

#include <ode/ode.h>

#include "plant/number_format.hpp"
#include "plant/pad_contact.hpp"
#include "plant/planar.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <vector>

namespace plant {

const char* const kBodyNames[kNumBodies] = {"base",   "thigh_l", "shank_l", "foot_l",
                                             "thigh_r", "shank_r", "foot_r"};
const char* const kJointNames[kNumJoints] = {"hip_l", "knee_l", "ankle_l",
                                              "hip_r", "knee_r", "ankle_r"};

namespace {

// What the plant calls a fall (check_fall): its own verdict, not the controller's.
constexpr double kFallBaseLowFraction = 0.6;             // of the nominal base height
constexpr double kFallBasePitchRad = 30.0 * kPi / 180.0;
constexpr double kTippedFootLoadN = 20.0, kTippedFootPitchRad = 10.0 * kPi / 180.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// A sub-step that starts with a sole point deeper than kPadFineFraction·t_pad
// is integrated in this many pieces: there Eq. 14's stiffness outruns the
// normal sub-step (docs/plant.md, "The pad's limit").
constexpr int kFineSplit = 16;
// Out-of-plane extent given to every body. The planar dynamics never see it;
// it only keeps ODE's 3x3 inertia tensors well conditioned.
constexpr double kOutOfPlaneRadius = 0.02;

// A control period's sums over its sub-steps, each weighted by its share of
// the period, for the period averages the sensors and truth.csv report.
struct PeriodSums {
    std::array<double, 2> fx{}, fz{}, my{};
    double x_fz = 0.0, push = 0.0;
};

struct Planar {   // CoM state of one body in robot coordinates
    Vec2 c, v;
    double th, w;
};

Planar read_body(dBodyID b) {
    const dReal* p = dBodyGetPosition(b);
    const dReal* R = dBodyGetRotation(b);
    const dReal* v = dBodyGetLinearVel(b);
    const dReal* w = dBodyGetAngularVel(b);
    // R is row-major 3x4; column 0 is the image of body X, whose angle in
    // the ODE XY plane is rotZ.
    return Planar{Vec2(p[0], p[1]), Vec2(v[0], v[1]), -std::atan2(R[4], R[0]), -w[2]};
}

// Serialise ODE init across Plant objects: ODE wants one dInitODE2 per
// process and one dCloseODE after the last user.
std::mutex g_ode_mutex;
int g_ode_users = 0;

int child_body(int joint) { return 1 + joint; }                  // hip_l -> thigh_l, ...
int parent_body(int joint) { return joint % 3 == 0 ? 0 : joint; }  // hip's parent is the base

// One truth.csv field: "%.9g" (number_format.hpp).
void put(std::string& out, double v) {
    if (!out.empty()) out += ',';
    // NaN's sign would decide "nan" or "-nan"; files must not depend on how
    // a NaN was produced.
    if (std::isnan(v)) {
        out += "nan";
        return;
    }
    append_g9(out, v + 0.0);   // + 0.0: no "-0"
}

}  // namespace

struct Plant::Impl {
    Config cfg;
    int n_pts = 0;
    Vec2 foot_com_local;     // foot CoM relative to the ankle, foot frame
    Vec2 ankle_local;        // ankle relative to the foot CoM, foot frame
    dWorldID world = nullptr;
    std::array<dBodyID, kNumBodies> bodies{};
    dJointID hold = nullptr;                 // the hang rig's fixed joint, if any
    std::array<std::vector<Vec2>, 2> sole;   // sole points, foot frame, relative to the foot CoM
    std::vector<PadContact> pads;            // one per foot
    std::vector<PadContact::PointForce> point_forces;   // scratch, reused every sub-step
    mutable std::string row;                             // scratch for truth.csv, reused every period
    // Every body's state at the end of the last period, read from ODE once
    // (one atan2 per body) for everything that reports it.
    std::array<Planar, kNumBodies> state{};

    std::array<double, kNumJoints> tau{};
    uint64_t cycles = 0;
    double nominal_z = 0.0;

    // Outputs of the last control period.
    std::array<FootWrench, 2> wrench{};
    double zmp_x = kNaN;
    double push_avg = 0.0;
    ImuSample imu{};
    std::array<double, 2> pen{};
    bool pad_bottomed = false;  // latched for the whole run, so one bad instant stays visible
    double max_oop = 0.0;
    FallStatus fall;
    ModelValidity validity;
    std::array<dJointID, kNumJoints> stops{};   // null without joint_limits
    std::array<dJointFeedback, kNumJoints> feedback{};
    std::array<double, kNumJoints> stop_torque_sum{};   // this period's sub-steps
    std::array<double, 2> last_pen{};                   // deepest point per foot at the last evaluation

    explicit Impl(const Config& c);
    ~Impl();
    void validate_config() const;
    void build_soles();
    std::array<dMass, kNumBodies> mass_properties() const;
    double placement_height() const;
    void create_bodies(const std::array<Planar, kNumBodies>& pose, const std::array<dMass, kNumBodies>& masses);
    void create_joints(const std::array<Planar, kNumBodies>& pose);
    double time_at(uint64_t substep_index) const {
        // Integer step count times dt, so time never accumulates rounding.
        return static_cast<double>(substep_index) * cfg.physics_dt_s;
    }
    std::array<Planar, kNumBodies> forward_kinematics(double base_z) const;
    std::array<Planar, kNumBodies> forward_kinematics(const Vec2& hip, double pitch,
                                                      const std::array<double, kNumJoints>& q,
                                                      const Vec2& v_hip, double w,
                                                      const std::array<double, kNumJoints>& qd) const;
    void apply_joint_torques();
    void apply_contact(int side, double h, double weight, PeriodSums& sums);
    bool pushed_cycle() const;
    void apply_push(double weight, PeriodSums& sums);
    void substep(double h, double weight, bool pushed, PeriodSums& sums);
    bool deep_contact() const;
    void measure_plane_drift();
    void update_penetration();
    void check_fall();
    void check_diverged(uint64_t substep_index) const;
    void refresh_state();
    void update_stop_angles();
    void accumulate_stop_torques(double weight);
    void record_stop_torques();
};

// A Config the plant cannot be: thrown before anything is built.
void Plant::Impl::validate_config() const {
    auto require = [](bool ok, const char* what) {
        if (!ok) throw std::invalid_argument(std::string("impossible plant parameter: ") + what);
    };
    require(cfg.physics_dt_s > 0.0 && cfg.substeps >= 1, "the physics step must be > 0");
    require(cfg.contact_points >= 1, "contact_points must be >= 1");
    require(cfg.pad.thickness_m > 0.0, "pad_thickness_m must be > 0");
    require(cfg.pad.k0_n_per_m > 0.0 && cfg.pad.kh_n_per_m > 0.0, "pad stiffnesses must be > 0");
    require(cfg.base_mass_kg > 0.0 && cfg.thigh_mass_kg > 0.0 && cfg.shank_mass_kg > 0.0 &&
                cfg.foot_mass_kg > 0.0, "every mass must be > 0");
    require(cfg.thigh_len_m > 0.0 && cfg.shank_len_m > 0.0 && cfg.ankle_height_m > 0.0 &&
                cfg.sole_heel_m + cfg.sole_toe_m > 0.0 && cfg.base_height_m > 0.0 && cfg.base_length_m > 0.0,
            "every length must be > 0");
    for (int j = 0; cfg.joint_limits && j < kNumJoints; ++j) {
        const double q = cfg.q0_rad[static_cast<size_t>(j)];
        if (q < cfg.q_min_rad[static_cast<size_t>(j % 3)] || q > cfg.q_max_rad[static_cast<size_t>(j % 3)])
            throw std::invalid_argument(std::string("plant::Config: initial ") + kJointNames[j] +
                                        " outside its joint stops");
    }
}

// The contact points along each sole, and a pad under each foot.
void Plant::Impl::build_soles() {
    n_pts = cfg.contact_points;
    // A uniform foot box has its CoM at the centre of the box, which is under
    // the ankle when the sole is centred (heel == toe, the default).
    const double cx = 0.5 * (cfg.sole_toe_m - cfg.sole_heel_m);
    foot_com_local = Vec2(cx, -0.5 * cfg.ankle_height_m);
    ankle_local = -foot_com_local;
    for (int side = 0; side < 2; ++side) {
        auto& pts = sole[static_cast<size_t>(side)];
        pts.resize(static_cast<size_t>(n_pts));
        const double len = cfg.sole_heel_m + cfg.sole_toe_m;
        for (int i = 0; i < n_pts; ++i) {
            // One point sits mid-sole; otherwise heel to toe inclusive.
            const double s = n_pts == 1 ? cx : -cfg.sole_heel_m + len * i / (n_pts - 1);
            pts[static_cast<size_t>(i)] = Vec2(s, -cfg.ankle_height_m) - foot_com_local;
        }
        pads.emplace_back(cfg.pad, pts);
    }
}

// Every body's mass and inertia: pure arithmetic, so a bad Config is
// rejected before any ODE resource exists that would need unwinding.
std::array<dMass, kNumBodies> Plant::Impl::mass_properties() const {
    const double r = kOutOfPlaneRadius, d = 2.0 * r;
    auto box = [d](double m, double a, double b) {   // a along body X, b along body Y
        return std::array<double, 3>{m * (b * b + d * d) / 12, m * (a * a + d * d) / 12,
                                     m * (a * a + b * b) / 12};
    };
    auto rod = [r](double m, double len) {           // rod along body Y
        return std::array<double, 3>{m * (3 * r * r + len * len) / 12, m * r * r / 2,
                                     m * len * len / 12};
    };
    const std::array<std::array<double, 3>, 3> leg_inertia = {
        rod(cfg.thigh_mass_kg, cfg.thigh_len_m), rod(cfg.shank_mass_kg, cfg.shank_len_m),
        box(cfg.foot_mass_kg, cfg.sole_heel_m + cfg.sole_toe_m, cfg.ankle_height_m)};
    const double leg_mass[3] = {cfg.thigh_mass_kg, cfg.shank_mass_kg, cfg.foot_mass_kg};
    std::array<dMass, kNumBodies> masses{};
    for (int i = 0; i < kNumBodies; ++i) {
        const auto I = i == 0 ? box(cfg.base_mass_kg, cfg.base_length_m, cfg.base_height_m)
                              : leg_inertia[static_cast<size_t>((i - 1) % 3)];
        const double m = i == 0 ? cfg.base_mass_kg : leg_mass[(i - 1) % 3];
        dMass& mass = masses[static_cast<size_t>(i)];
        dMassSetParameters(&mass, m, 0, 0, 0, I[0], I[1], I[2], 0, 0, 0);
        if (!(m > 0.0) || !dMassCheck(&mass))
            throw std::invalid_argument("plant::Config: bad mass or link dimensions");
    }
    return masses;
}

// The base height that places the robot: FK at base z = 0, then lifted so
// the lowest sole point rests on the pad surface (the rigid sole sits on
// top of the pad).
double Plant::Impl::placement_height() const {
    if (!cfg.start_on_ground || cfg.hang_base) return cfg.base_z0_m;
    const auto pose0 = forward_kinematics(0.0);
    double lowest = std::numeric_limits<double>::infinity();
    for (int side = 0; side < 2; ++side) {
        const Planar& f = pose0[static_cast<size_t>(3 + 3 * side)];
        for (const Vec2& sp : sole[static_cast<size_t>(side)])
            lowest = std::min(lowest, to_world(f.c, f.th, sp).y());
    }
    return cfg.pad.thickness_m - lowest;
}

void Plant::Impl::create_bodies(const std::array<Planar, kNumBodies>& pose,
                                const std::array<dMass, kNumBodies>& masses) {
    {
        std::lock_guard<std::mutex> lock(g_ode_mutex);
        if (g_ode_users++ == 0) dInitODE2(0);
    }
    world = dWorldCreate();
    dWorldSetGravity(world, 0, -cfg.gravity_m_s2, 0);
    for (int i = 0; i < kNumBodies; ++i) {
        dBodyID b = dBodyCreate(world);
        dBodySetMass(b, &masses[static_cast<size_t>(i)]);
        const Planar& p = pose[static_cast<size_t>(i)];
        dBodySetPosition(b, p.c.x(), p.c.y(), 0);
        dMatrix3 R;
        dRFromAxisAndAngle(R, 0, 0, 1, -p.th);
        dBodySetRotation(b, R);
        bodies[static_cast<size_t>(i)] = b;
    }
}

// Ball joints (3 rows), not hinges (5): a planar motion needs no axis rows
// (docs/plant.md, "Planarity"); each stop is a one-axis motor, a row only while
// engaged. Anchors come from the placed bodies, so this runs after placement.
void Plant::Impl::create_joints(const std::array<Planar, kNumBodies>& pose) {
    for (int j = 0; j < kNumJoints; ++j) {
        const size_t i = static_cast<size_t>(j);
        dBodyID parent = bodies[static_cast<size_t>(parent_body(j))];
        dBodyID child = bodies[static_cast<size_t>(child_body(j))];
        const Planar& pc = pose[static_cast<size_t>(child_body(j))];
        const double len_child[3] = {cfg.thigh_len_m, cfg.shank_len_m, 0.0};
        // The joint sits at the proximal end of each link: the hip at the
        // top of the thigh, etc.; for the foot it is the ankle.
        Vec2 a = j % 3 == 2 ? to_world(pc.c, pc.th, ankle_local)
                            : Vec2(pc.c - 0.5 * len_child[j % 3] * down(pc.th));
        dJointID ball = dJointCreateBall(world, nullptr);
        dJointAttach(ball, parent, child);
        dJointSetBallAnchor(ball, a.x(), a.y(), 0);
        if (cfg.joint_limits) {
            // User mode: the plant gives the motor the angle every sub-step
            // (update_stop_angles). Axis ODE +Z, parent as body 1: the stop acts
            // on rotZ(parent) - rotZ(child) = q (pitch = -rotZ).
            dJointID stop = dJointCreateAMotor(world, nullptr);
            dJointAttach(stop, parent, child);
            dJointSetAMotorMode(stop, dAMotorUser);
            dJointSetAMotorNumAxes(stop, 1);
            dJointSetAMotorAxis(stop, 0, 1, 0, 0, 1);
            dJointSetAMotorParam(stop, dParamLoStop, cfg.q_min_rad[i % 3]);
            dJointSetAMotorParam(stop, dParamHiStop, cfg.q_max_rad[i % 3]);
            dJointSetAMotorParam(stop, dParamBounce, 0.0);
            dJointSetFeedback(stop, &feedback[i]);
            stops[i] = stop;
        }
    }
    // No Plane2D joint: every force acts in the plane and every torque about
    // its normal, every inertia has a principal axis on that normal, so the
    // motion stays planar by construction; measure_plane_drift() checks it.
    if (cfg.hang_base) {
        // Held by a fixed joint to the world: a rig for free leg swinging.
        hold = dJointCreateFixed(world, nullptr);
        dJointAttach(hold, bodies[0], nullptr);
        dJointSetFixed(hold);
    }
}

Plant::Impl::Impl(const Config& c) : cfg(c) {
    validate_config();
    build_soles();
    const auto masses = mass_properties();
    nominal_z = placement_height();
    const auto pose = forward_kinematics(nominal_z);
    create_bodies(pose, masses);
    create_joints(pose);
    // Before the first period the robot is at rest; report the IMU as if
    // it were supported so that the first sample is not a spurious 0 g.
    const double th = pose[0].th;
    imu.pitch_rad = th;
    const Vec2 sf(0.0, cfg.gravity_m_s2);
    imu.ax_m_s2 = sf.dot(fwd(th));
    imu.az_m_s2 = sf.dot(up(th));
    refresh_state();
    update_penetration();
}

Plant::Impl::~Impl() {
    if (world) dWorldDestroy(world);
    std::lock_guard<std::mutex> lock(g_ode_mutex);
    if (--g_ode_users == 0) dCloseODE();
}

// The initial posture of the Config, at rest.
std::array<Planar, kNumBodies> Plant::Impl::forward_kinematics(double base_z) const {
    return forward_kinematics(Vec2(cfg.base_x0_m, base_z), cfg.base_pitch0_rad, cfg.q0_rad, Vec2::Zero(), 0.0,
                              std::array<double, kNumJoints>{});
}

// CoM states of every body for the base (hip) at `hip` with pitch `pitch`,
// moving at v_hip and w, and the joints at q, turning at qd.
std::array<Planar, kNumBodies> Plant::Impl::forward_kinematics(const Vec2& hip, double pitch,
                                                               const std::array<double, kNumJoints>& q,
                                                               const Vec2& v_hip, double w,
                                                               const std::array<double, kNumJoints>& qd) const {
    std::array<Planar, kNumBodies> out{};
    out[0] = Planar{hip, v_hip, pitch, w};
    for (int side = 0; side < 2; ++side) {
        const size_t k = static_cast<size_t>(3 * side);
        const double th_t = pitch + q[k];
        const double th_s = th_t + q[k + 1];
        const double th_f = th_s + q[k + 2];
        const double w_t = w + qd[k], w_s = w_t + qd[k + 1], w_f = w_s + qd[k + 2];
        const Vec2 knee = hip + cfg.thigh_len_m * down(th_t);
        const Vec2 ankle = knee + cfg.shank_len_m * down(th_s);
        const Vec2 c_t = hip + 0.5 * cfg.thigh_len_m * down(th_t);
        const Vec2 c_s = knee + 0.5 * cfg.shank_len_m * down(th_s);
        const Vec2 c_f = to_world(ankle, th_f, foot_com_local);
        // Each joint is a point of both bodies it connects, so its velocity
        // carries down the chain from the hip.
        const Vec2 v_knee = point_vel(v_hip, w_t, knee - hip);
        const Vec2 v_ankle = point_vel(v_knee, w_s, ankle - knee);
        out[k + 1] = Planar{c_t, point_vel(v_hip, w_t, c_t - hip), th_t, w_t};
        out[k + 2] = Planar{c_s, point_vel(v_knee, w_s, c_s - knee), th_s, w_s};
        out[k + 3] = Planar{c_f, point_vel(v_ankle, w_f, c_f - ankle), th_f, w_f};
    }
    return out;
}

void Plant::Impl::apply_joint_torques() {
    // ODE clears accumulated forces after every step, so this runs per sub-step.
    for (int j = 0; j < kNumJoints; ++j) {
        const double t = tau[static_cast<size_t>(j)];
        dBodyAddTorque(bodies[static_cast<size_t>(child_body(j))], 0, 0, -t);
        dBodyAddTorque(bodies[static_cast<size_t>(parent_body(j))], 0, 0, t);
    }
}

// Eq. 14 per sole point plus the anchored horizontal spring-damper, for a
// sub-step h that is `weight` of the period; adds its share of the ankle
// wrench and of sum(x f_z - z f_x) (the ZMP) to sums.
void Plant::Impl::apply_contact(int side, double h, double weight, PeriodSums& sums) {
    const size_t s = static_cast<size_t>(side);
    dBodyID foot = bodies[3 + 3 * s];
    const Planar f = read_body(foot);
    const Vec2 ankle = to_world(f.c, f.th, ankle_local);
    // Apply the force in the foot CoM's own ODE Z plane so that it creates no
    // torque about ODE X or Y, which would only feed the out-of-plane drift.
    const double z_ode = dBodyGetPosition(foot)[2];
    const PadContact::Contact pc = pads[s].evaluate(f.c, f.th, f.v, f.w, point_forces);
    last_pen[s] = pc.max_pen_m;
    pad_bottomed = pad_bottomed || pc.bottomed;
    if (!fall.fell) {
        validity.max_penetration_m[s] = std::max(validity.max_penetration_m[s], pc.max_pen_m);
        if (pc.bottomed) validity.pad_bottomed_s[s] += h;
    }
    for (const PadContact::PointForce& pf : point_forces) {
        dBodyAddForceAtPos(foot, pf.force.x(), pf.force.y(), 0, pf.pos.x(), pf.pos.y(), z_ode);
        const Vec2 r = pf.pos - ankle;
        sums.fx[s] += weight * pf.force.x();
        sums.fz[s] += weight * pf.force.y();
        sums.my[s] += weight * (r.y() * pf.force.x() - r.x() * pf.force.y());
        // Moment balance on the ground plane (z = 0): a horizontal force
        // at the sole's height shifts the ZMP too, not only the vertical ones.
        sums.x_fz += weight * (pf.pos.x() * pf.force.y() - pf.pos.y() * pf.force.x());
    }
}

// Whether the push window holds the cycle being stepped.
bool Plant::Impl::pushed_cycle() const {
    const PushWindow w = push_window(cfg);
    return cycles >= w.first_cycle && cycles < w.first_cycle + w.cycles;
}

// The disturbance, on a sub-step of a pushed cycle.
void Plant::Impl::apply_push(double weight, PeriodSums& sums) {
    if (cfg.push_body == 0) {
        dBodyAddForce(bodies[0], cfg.push_force_n, 0, 0);
    } else {
        // At the ankle: no moment about the sensor's point.
        dBodyID foot = bodies[static_cast<size_t>(3 + 3 * (cfg.push_body - 1))];
        const Planar f = read_body(foot);
        const Vec2 ankle = to_world(f.c, f.th, ankle_local);
        dBodyAddForceAtPos(foot, cfg.push_force_n, 0, 0, ankle.x(), ankle.y(), dBodyGetPosition(foot)[2]);
    }
    sums.push += weight * cfg.push_force_n;
}

// One dWorldStep of length h; every force is applied again because ODE
// clears them after each step.
void Plant::Impl::substep(double h, double weight, bool pushed, PeriodSums& sums) {
    apply_joint_torques();
    apply_contact(0, h, weight, sums);
    apply_contact(1, h, weight, sums);
    if (pushed) apply_push(weight, sums);
    update_stop_angles();
    dWorldStep(world, h);
    accumulate_stop_torques(weight);
}

bool Plant::Impl::deep_contact() const {
    const double deep = kPadFineFraction * cfg.pad.thickness_m;
    return last_pen[0] > deep || last_pen[1] > deep;
}

// The largest excursion from the plane: a position off it, or the tilt of a
// body's rotation axis away from its normal (sine of the angle, times the
// robot's largest length scale, 0.3 m, to make it a distance).
void Plant::Impl::measure_plane_drift() {
    for (dBodyID b : bodies) {
        const dReal* p = dBodyGetPosition(b);
        const dReal* R = dBodyGetRotation(b);
        const double tilt = std::max(std::abs(R[8 + 0]), std::abs(R[8 + 1]));   // body X, Y axes' ODE-Z parts
        max_oop = std::max({max_oop, std::abs(p[2]), 0.3 * tilt});
    }
}

// An unstable controller makes the state grow geometrically, and ODE would abort
// the process on a NaN quaternion; stopping while the numbers are still finite
// lets the caller keep its logs and report the cause.
void Plant::Impl::check_diverged(uint64_t substep_index) const {
    for (dBodyID b : bodies) {
        const dReal* v = dBodyGetLinearVel(b);
        const dReal* w = dBodyGetAngularVel(b);
        const double vv = v[0] * v[0] + v[1] * v[1], ww = w[2] * w[2];
        if (!(vv < 1e6) || !(ww < 1e8))   // 1000 m/s, 10000 rad/s; also catches NaN
            throw std::runtime_error("plant: integration diverged at t=" +
                                     std::to_string(time_at(substep_index)) + " s");
    }
}

void Plant::Impl::refresh_state() {
    for (int i = 0; i < kNumBodies; ++i) state[static_cast<size_t>(i)] = read_body(bodies[static_cast<size_t>(i)]);
}

// Each stop motor needs its joint's angle before every step (user mode):
// rotZ(parent) - rotZ(child) from the two rotations' cosines and sines, one
// atan2 a joint, already wrapped to (-pi, pi].
void Plant::Impl::update_stop_angles() {
    for (int j = 0; cfg.joint_limits && j < kNumJoints; ++j) {
        const dReal* p = dBodyGetRotation(bodies[static_cast<size_t>(parent_body(j))]);
        const dReal* c = dBodyGetRotation(bodies[static_cast<size_t>(child_body(j))]);
        // R[0] = cos(rotZ), R[4] = sin(rotZ) for a rotation about ODE +Z.
        const double sin_q = p[4] * c[0] - p[0] * c[4], cos_q = p[0] * c[0] + p[4] * c[4];
        dJointSetAMotorAngle(stops[static_cast<size_t>(j)], 0, std::atan2(sin_q, cos_q));
    }
}

// What each stop applied in the last step, about the joint axis: the motor's
// feedback is its torque alone. Summed per period; record_stop_torques()
// keeps the worst period average.
void Plant::Impl::accumulate_stop_torques(double weight) {
    for (int j = 0; cfg.joint_limits && j < kNumJoints; ++j)
        stop_torque_sum[static_cast<size_t>(j)] += weight * std::abs(feedback[static_cast<size_t>(j)].t1[2]);
}

void Plant::Impl::record_stop_torques() {
    for (double& sum : stop_torque_sum) {
        if (!fall.fell)
            validity.max_stop_torque_nm = std::max(validity.max_stop_torque_nm, sum / cfg.substeps);
        sum = 0.0;
    }
}

// Geometric penetration at the end of the period (unclamped, so a bottomed
// out pad shows as p > t_pad); 0 when the foot is clear of the pad.
void Plant::Impl::update_penetration() {
    for (int side = 0; side < 2; ++side) {
        const Planar& f = state[static_cast<size_t>(3 + 3 * side)];
        pen[static_cast<size_t>(side)] = pads[static_cast<size_t>(side)].max_penetration(f.c, f.th);
    }
}

// Evaluated once per control period: a fall is a slow event next to 1 ms, and
// the controller can only react at that rate anyway.
void Plant::Impl::check_fall() {
    if (fall.fell) return;
    std::string reason;
    const Planar& base = state[0];
    if (base.c.y() < kFallBaseLowFraction * nominal_z) {
        reason = "base_low";
    } else if (std::abs(base.th) > kFallBasePitchRad) {
        reason = "base_pitch";
    } else {
        const double hl = 0.5 * cfg.base_length_m, hh = 0.5 * cfg.base_height_m;
        for (int i = 0; i < kNumBodies && reason.empty(); ++i) {
            if (i % 3 == 0 && i != 0) continue;   // feet are allowed on the ground
            const Planar& b = state[static_cast<size_t>(i)];
            // Base box corners, or the two ends of a rod along body Y.
            const double half = 0.5 * ((i - 1) % 3 == 0 ? cfg.thigh_len_m : cfg.shank_len_m);
            const std::array<Vec2, 4> pts =
                i == 0 ? std::array<Vec2, 4>{Vec2(-hl, -hh), Vec2(hl, -hh), Vec2(-hl, hh), Vec2(hl, hh)}
                       : std::array<Vec2, 4>{Vec2(0, half), Vec2(0, -half), Vec2(0, half), Vec2(0, -half)};
            for (const Vec2& l : pts)
                if (to_world(b.c, b.th, l).y() < 0.0) {
                    reason = std::string("body_contact:") + kBodyNames[i];
                    break;
                }
        }
        for (int side = 0; side < 2 && reason.empty(); ++side) {
            const double th = state[static_cast<size_t>(3 + 3 * side)].th;
            if (wrench[static_cast<size_t>(side)].fz_n > kTippedFootLoadN && std::abs(th) > kTippedFootPitchRad)
                reason = side == 0 ? "foot_tipped:l" : "foot_tipped:r";
        }
    }
    if (!reason.empty()) {
        fall.fell = true;
        fall.time_s = time_at(cycles * static_cast<uint64_t>(cfg.substeps));
        fall.reason = reason;
    }
}

Plant::Plant(const Config& cfg) : impl_(new Impl(cfg)) {}
Plant::~Plant() { delete impl_; }

void Plant::set_joint_torques(const std::array<double, kNumJoints>& tau_nm) {
    // A NaN torque would silently poison the ODE state; refuse it here.
    for (double t : tau_nm)
        if (!std::isfinite(t)) throw std::invalid_argument("plant: non-finite joint torque");
    impl_->tau = tau_nm;
}

void Plant::step() {
    Impl& m = *impl_;
    const Config& c = m.cfg;
    PeriodSums sums;
    const Vec2 v0 = m.state[0].v;
    const uint64_t first = m.cycles * static_cast<uint64_t>(c.substeps);
    const bool pushed = m.pushed_cycle();

    for (int i = 0; i < c.substeps; ++i) {
        // The depth seen at the last evaluation decides; one sub-step moves
        // a point by a small fraction of the pad.
        const int split = m.deep_contact() ? kFineSplit : 1;
        for (int k = 0; k < split; ++k) m.substep(c.physics_dt_s / split, 1.0 / split, pushed, sums);
        m.check_diverged(first + static_cast<uint64_t>(i) + 1);
    }
    ++m.cycles;

    const double ns = static_cast<double>(c.substeps);
    double fz_total = 0.0;
    for (size_t s = 0; s < 2; ++s) {
        m.wrench[s] = FootWrench{sums.fx[s] / ns, sums.fz[s] / ns, sums.my[s] / ns};
        fz_total += m.wrench[s].fz_n;
    }
    // Centre of pressure from the period-averaged forces, so it matches the
    // averaged wrenches the F/T sensors report for the same period.
    m.zmp_x = fz_total >= 1.0 ? (sums.x_fz / ns) / fz_total : kNaN;
    m.push_avg = sums.push / ns;

    m.refresh_state();
    const Planar& base = m.state[0];
    const double period = c.physics_dt_s * ns;
    const Vec2 sf = (base.v - v0) / period + Vec2(0.0, c.gravity_m_s2);
    // Rotated with the end-of-period pitch, matching the pitch sample.
    m.imu = ImuSample{base.th, base.w, sf.dot(fwd(base.th)), sf.dot(up(base.th))};

    m.update_penetration();
    m.measure_plane_drift();
    m.record_stop_torques();
    if (!m.fall.fell) m.validity.max_out_of_plane_m = m.max_oop;
    m.check_fall();
}

const Config& Plant::config() const { return impl_->cfg; }

uint64_t cycle_nearest(double t_s, const Config& c) {
    // A millionth of a cycle past the half: 2.2875 s is 2288 cycles even where
    // the division lands a rounding error short of 2287.5.
    const double k = std::floor(t_s / (c.physics_dt_s * c.substeps) + 0.5 + 1e-6);
    return k > 0.0 ? static_cast<uint64_t>(k) : 0;
}

PushWindow push_window(const Config& c) {
    return PushWindow{cycle_nearest(c.push_start_s, c), cycle_nearest(c.push_duration_s, c)};
}

void Plant::set_push_force(double force_n) {
    Config& c = impl_->cfg;
    if (impl_->cycles > push_window(c).first_cycle) throw std::logic_error("plant: the push window has begun");
    if (!std::isfinite(force_n)) throw std::invalid_argument("plant: non-finite push force");
    c.push_force_n = force_n;
}

void Plant::set_state(double base_x, double base_z, double base_pitch, const std::array<double, kNumJoints>& q,
                      const std::array<double, kNumJoints>& qd, double base_vx, double base_vz,
                      double base_wy) {
    Impl& m = *impl_;
    const Config& c = m.cfg;
    bool finite = std::isfinite(base_x) && std::isfinite(base_z) && std::isfinite(base_pitch) &&
                  std::isfinite(base_vx) && std::isfinite(base_vz) && std::isfinite(base_wy);
    for (int j = 0; j < kNumJoints; ++j)
        finite = finite && std::isfinite(q[static_cast<size_t>(j)]) && std::isfinite(qd[static_cast<size_t>(j)]);
    if (!finite) throw std::invalid_argument("plant::set_state: non-finite state");
    for (int j = 0; c.joint_limits && j < kNumJoints; ++j) {
        // The stops would kick an angle outside them back at once.
        const double qj = q[static_cast<size_t>(j)];
        if (qj < c.q_min_rad[static_cast<size_t>(j % 3)] || qj > c.q_max_rad[static_cast<size_t>(j % 3)])
            throw std::invalid_argument(std::string("plant::set_state: ") + kJointNames[j] +
                                        " outside its joint stops");
    }

    const auto pose = m.forward_kinematics(Vec2(base_x, base_z), base_pitch, q, Vec2(base_vx, base_vz), base_wy, qd);
    for (int i = 0; i < kNumBodies; ++i) {
        dBodyID b = m.bodies[static_cast<size_t>(i)];
        const Planar& p = pose[static_cast<size_t>(i)];
        dBodySetPosition(b, p.c.x(), p.c.y(), 0);
        dMatrix3 R;
        dRFromAxisAndAngle(R, 0, 0, 1, -p.th);
        dBodySetRotation(b, R);
        dBodySetLinearVel(b, p.v.x(), p.v.y(), 0);
        dBodySetAngularVel(b, 0, 0, -p.w);
    }
    // The hinges keep their anchors in body coordinates, which the placement
    // respects; the rig's fixed joint remembers a world pose, so renew it.
    if (m.hold) dJointSetFixed(m.hold);
    // An anchor belongs to a touchdown that no longer happened.
    m.pads.clear();
    for (int side = 0; side < 2; ++side) m.pads.emplace_back(c.pad, m.sole[static_cast<size_t>(side)]);
    m.refresh_state();
    m.update_penetration();
}

double Plant::time_s() const {
    return impl_->time_at(impl_->cycles * static_cast<uint64_t>(impl_->cfg.substeps));
}
uint64_t Plant::cycles() const { return impl_->cycles; }

std::array<double, kNumJoints> Plant::joint_q_rad() const {
    std::array<double, kNumJoints> q{};
    for (int j = 0; j < kNumJoints; ++j) {
        const double d = impl_->state[static_cast<size_t>(child_body(j))].th -
                         impl_->state[static_cast<size_t>(parent_body(j))].th;
        // Body pitches are each wrapped to (-pi, pi]; wrap the difference too.
        q[static_cast<size_t>(j)] = std::remainder(d, 2.0 * kPi);
    }
    return q;
}

std::array<double, kNumJoints> Plant::joint_qd_rad_s() const {
    std::array<double, kNumJoints> qd{};
    for (int j = 0; j < kNumJoints; ++j)
        qd[static_cast<size_t>(j)] = impl_->state[static_cast<size_t>(child_body(j))].w -
                                     impl_->state[static_cast<size_t>(parent_body(j))].w;
    return qd;
}

std::array<double, kNumJoints> Plant::joint_tau_nm() const { return impl_->tau; }

FootWrench Plant::foot_wrench(int side) const {
    if (side < 0 || side > 1) throw std::out_of_range("plant::foot_wrench: side must be 0 or 1");
    return impl_->wrench[static_cast<size_t>(side)];
}

FootWrench Plant::sensed_wrench(int side) const {
    FootWrench w = foot_wrench(side);
    if (impl_->cfg.push_body == side + 1) w.fx_n += impl_->push_avg;
    return w;
}

ImuSample Plant::imu() const { return impl_->imu; }

BodyState Plant::body(int index) const {
    if (index < 0 || index >= kNumBodies) throw std::out_of_range("plant::body: bad index");
    const Planar& b = impl_->state[static_cast<size_t>(index)];
    return BodyState{b.c.x(), b.c.y(), b.th, b.v.x(), b.v.y(), b.w};
}

double Plant::true_zmp_x_m() const { return impl_->zmp_x; }
double Plant::push_fx_n() const { return impl_->push_avg; }
double Plant::nominal_base_height_m() const { return impl_->nominal_z; }
const FallStatus& Plant::fall() const { return impl_->fall; }
double Plant::max_out_of_plane_m() const { return impl_->max_oop; }
const ModelValidity& Plant::validity() const { return impl_->validity; }

void Plant::write_truth_header(std::FILE* f) {
    std::string h = "t";
    auto col = [&h](const std::string& name) { h += ',' + name; };
    for (const char* b : kBodyNames)
        for (const char* s : {"_x", "_z", "_pitch", "_vx", "_vz", "_wy"}) col(std::string(b) + s);
    for (const char* s : {"fx_l", "fz_l", "my_l", "fx_r", "fz_r", "my_r", "zmp_x_true", "push_fx"})
        col(s);
    for (const char* prefix : {"q_", "qd_", "tau_"})
        for (const char* j : kJointNames) col(std::string(prefix) + j);
    for (const char* s : {"pen_l", "pen_r", "pad_bottomed"}) col(s);
    h += '\n';
    std::fputs(h.c_str(), f);
}

void Plant::write_truth_row(std::FILE* f) const {
    std::string& r = impl_->row;
    r.clear();
    put(r, time_s());
    for (int i = 0; i < kNumBodies; ++i) {
        const BodyState b = body(i);
        for (double v : {b.x_m, b.z_m, b.pitch_rad, b.vx_m_s, b.vz_m_s, b.wy_rad_s}) put(r, v);
    }
    for (const FootWrench& w : impl_->wrench)
        for (double v : {w.fx_n, w.fz_n, w.my_nm}) put(r, v);
    put(r, impl_->zmp_x);
    put(r, impl_->push_avg);
    for (const auto& a : {joint_q_rad(), joint_qd_rad_s(), impl_->tau})
        for (double v : a) put(r, v);
    put(r, impl_->pen[0]);
    put(r, impl_->pen[1]);
    put(r, impl_->pad_bottomed ? 1.0 : 0.0);
    r += '\n';
    std::fwrite(r.data(), 1, r.size(), f);
}

}  // namespace plant
