// pad-rig: one foot block on the pad, for the plant's physics tests.
//
// The block is the plant's foot (a uniform box, its sole points at the same
// places) carrying an extra mass, on the same PadContact code and the same
// ODE stepping as the robot, with nothing else in the world. The tests
// compare what it does with independent calculations: the static
// penetration, the bounce of a drop, the horizontal spring and the slip.
//
// Output: CSV, one row per physics sub-step:
//   t, x, z (CoM), vx, vz, pitch, pen (largest), fx, fz (ground on block), bottomed (latched)
#include <ode/ode.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "cli_numbers.hpp"
#include "plant/pad_contact.hpp"

namespace {

struct Options {
    double mass_kg = 1.0;            // whole block
    double sole_length_m = 0.10;
    double height_m = 0.04;          // block height (the plant's ankle height)
    double z0_m = -1.0;              // rigid sole height at start; < 0: resting on the unloaded pad
    double vz0_m_s = 0.0;
    double force_x_n = 0.0;          // horizontal force at the CoM
    double force_z_n = 0.0;          // vertical force at the CoM (negative presses), from force_start_s
    double force_ramp_s = 0.0;       // both forces rise linearly to their value over this time
    double force_start_s = 0.0;
    bool lock_pitch = false;
    int points = 2;
    double dt_s = 1e-4;
    double duration_s = 1.0;
    double gravity_m_s2 = 9.81;
    plant::PadParams pad;
    std::string out;
};

void usage(std::FILE* f) {
    std::fprintf(f,
                 "usage: pad-rig --out FILE [options]\n"
                 "One foot block on the plant's pad model, for physics tests.\n\n"
                 "  --mass KG --sole-length M --height M --z0 M --vz0 M/S --lock-pitch\n"
                 "  --force-x N --force-z N --force-start S --force-ramp S --points N --dt S --duration S\n"
                 "  --k0 N/M --alpha S/M --kh N/M --bh NS/M --mu X --t-pad M\n\n"
                 "exit codes: 0 done, 1 file error, 2 bad arguments\n");
}


int parse(int argc, char** argv, Options& o) {
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--help") {
            usage(stdout);
            return 0;
        }
        if (a == "--lock-pitch") {
            o.lock_pitch = true;
            continue;
        }
        if (i + 1 >= argc) {
            std::fprintf(stderr, "pad-rig: %s needs a value\n", a.c_str());
            return 2;
        }
        const char* v = argv[++i];
        if (a == "--out") {
            o.out = v;
            continue;
        }
        struct Field { const char* name; double* dst; double lo, hi; };
        double points = o.points;
        const Field fields[] = {
            {"--mass", &o.mass_kg, 1e-3, 1e4},     {"--sole-length", &o.sole_length_m, 1e-3, 1.0},
            {"--height", &o.height_m, 1e-3, 1.0},  {"--z0", &o.z0_m, -1.0, 10.0},
            {"--vz0", &o.vz0_m_s, -10.0, 10.0},    {"--force-x", &o.force_x_n, -1e4, 1e4},
            {"--force-z", &o.force_z_n, -1e5, 1e5}, {"--force-ramp", &o.force_ramp_s, 0.0, 100.0},
            {"--force-start", &o.force_start_s, 0.0, 1e4}, {"--points", &points, 1.0, 64.0},
            {"--dt", &o.dt_s, 1e-7, 1e-2},         {"--duration", &o.duration_s, 1e-4, 100.0},
            {"--k0", &o.pad.k0_n_per_m, 1.0, 1e9}, {"--alpha", &o.pad.alpha_s_per_m, 0.0, 100.0},
            {"--kh", &o.pad.kh_n_per_m, 1.0, 1e9}, {"--bh", &o.pad.bh_ns_per_m, 0.0, 1e7},
            {"--mu", &o.pad.friction_mu, 0.0, 10.0}, {"--t-pad", &o.pad.thickness_m, 1e-5, 1.0},
        };
        bool found = false;
        for (const Field& f : fields) {
            if (a != f.name) continue;
            found = true;
            double x;
            if (!cli::parse_double(v, x) || x < f.lo || x > f.hi) {
                std::fprintf(stderr, "pad-rig: %s needs a number in [%g, %g], got '%s'\n", f.name, f.lo, f.hi, v);
                return 2;
            }
            *f.dst = x;
        }
        if (!found) {
            std::fprintf(stderr, "pad-rig: unknown option '%s' (see --help)\n", a.c_str());
            return 2;
        }
        o.points = static_cast<int>(points);
    }
    if (o.out.empty()) {
        std::fprintf(stderr, "pad-rig: --out FILE is required (see --help)\n");
        return 2;
    }
    return -1;
}

}  // namespace

int main(int argc, char** argv) {
    Options o;
    const int rc = parse(argc, argv, o);
    if (rc >= 0) return rc;
    std::FILE* out = std::fopen(o.out.c_str(), "w");
    if (!out) {
        std::fprintf(stderr, "pad-rig: cannot write %s: %s\n", o.out.c_str(), std::strerror(errno));
        return 1;
    }

    // The same point layout as the plant: heel to toe, evenly spaced, in the
    // block frame relative to its CoM (half the height above the sole).
    std::vector<plant::Vec2> pts;
    const double half = 0.5 * o.sole_length_m;
    for (int i = 0; i < o.points; ++i) {
        const double s = o.points == 1 ? 0.0 : -half + o.sole_length_m * i / (o.points - 1);
        pts.emplace_back(s, -0.5 * o.height_m);
    }
    plant::PadContact pad(o.pad, pts);

    dInitODE2(0);
    dWorldID world = dWorldCreate();
    dWorldSetGravity(world, 0, -o.gravity_m_s2, 0);
    dBodyID b = dBodyCreate(world);
    dMass m;
    const double d = 0.04;   // out-of-plane extent, as in the plant
    dMassSetParameters(&m, o.mass_kg, 0, 0, 0, o.mass_kg * (o.height_m * o.height_m + d * d) / 12,
                       o.mass_kg * (o.sole_length_m * o.sole_length_m + d * d) / 12,
                       o.mass_kg * (o.sole_length_m * o.sole_length_m + o.height_m * o.height_m) / 12, 0, 0,
                       0);
    dBodySetMass(b, &m);
    const double sole0 = o.z0_m < 0.0 ? o.pad.thickness_m : o.z0_m;
    dBodySetPosition(b, 0, sole0 + 0.5 * o.height_m, 0);
    dBodySetLinearVel(b, 0, o.vz0_m_s, 0);
    dJointID plane = dJointCreatePlane2D(world, nullptr);
    dJointAttach(plane, b, nullptr);
    if (o.lock_pitch) {
        // The Plane2D angular motor at zero speed holds the block level.
        dJointSetPlane2DAngleParam(plane, dParamVel, 0.0);
        dJointSetPlane2DAngleParam(plane, dParamFMax, 1e6);
    }

    std::fprintf(out, "t,x,z,vx,vz,pitch,pen,fx,fz,bottomed\n");
    std::vector<plant::PadContact::PointForce> forces;
    bool bottomed = false;
    const long steps = std::lround(o.duration_s / o.dt_s);
    for (long k = 0; k < steps; ++k) {
        const dReal* p = dBodyGetPosition(b);
        const dReal* R = dBodyGetRotation(b);
        const dReal* v = dBodyGetLinearVel(b);
        const dReal* w = dBodyGetAngularVel(b);
        const double th = -std::atan2(R[4], R[0]);
        const plant::Vec2 c(p[0], p[1]), vel(v[0], v[1]);
        if (pad.evaluate(c, th, vel, -w[2], forces).bottomed) bottomed = true;
        double fx = 0.0, fz = 0.0;
        for (const auto& f : forces) {
            dBodyAddForceAtPos(b, f.force.x(), f.force.y(), 0, f.pos.x(), f.pos.y(), p[2]);
            fx += f.force.x();
            fz += f.force.y();
        }
        const double t = k * o.dt_s;
        if (t >= o.force_start_s) {
            const double share = o.force_ramp_s > 0.0 ? std::min(1.0, (t - o.force_start_s) / o.force_ramp_s) : 1.0;
            dBodyAddForce(b, share * o.force_x_n, share * o.force_z_n, 0);
        }
        std::fprintf(out, "%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%d\n", t, c.x(), c.y(), vel.x(),
                     vel.y(), th, pad.max_penetration(c, th), fx, fz, bottomed ? 1 : 0);
        dWorldStep(world, o.dt_s);
    }
    std::fclose(out);
    dWorldDestroy(world);
    dCloseODE();
    return 0;
}
