// The foot pad of the paper (Eq. 14, Table 2), one foot at a time.
//
// Vertical, per sole point: f_z = k(p)·p·(1 + 1.5·alpha·pdot), clamped at
// f_z >= 0, with k(p) = k0/N·[1 + 0.1·tan(pi·p / (2·t_pad))] (Hunt-Crossley
// damping in the Marhefka-Orin form). Horizontal: a linear spring-damper
// k_h/N, b_h/N per point, anchored where the point touched down, limited to
// mu·f_z, and re-anchored when it slips. k0, k_h and b_h are per foot, so a
// level foot carries the same load at the same penetration whatever N.
//
// Eq. 14 is used as written up to kPadEq14Fraction·t_pad, where its
// stiffness is already very large and rising without bound.
// Deeper, the point has bottomed out and is reported so: that run has left
// the paper's pad law. The elastic force is then held at its value at the
// limit, which keeps the rest of such a run integrable (a fallen robot's
// feet can end up anywhere).
//
// The plant (ODE) and the pad rig (tests) share this code; it knows no ODE.
#pragma once

#include <vector>

#include "plant/planar.hpp"

namespace plant {

struct PadParams {
    double thickness_m = 0.01;
    double k0_n_per_m = 2.0e4;
    double alpha_s_per_m = 0.5;
    double kh_n_per_m = 1.5e5;
    double bh_ns_per_m = 1000.0;
    double friction_mu = 0.8;
};

// Eq. 14 is used as written up to this fraction of t_pad (docs/plant.md,
// "The pad's limit"); deeper, the pad has bottomed out: the elastic force is
// held at its value there and the run has left the model.
constexpr double kPadEq14Fraction = 0.997;
// Deeper than this the plant integrates finer (plant.cpp, kFineSplit): the
// tangent stiffness outruns the sub-step there.
constexpr double kPadFineFraction = 0.95;

// The elastic part of Eq. 14 for one of n points (no damping), held beyond
// kPadEq14Fraction·t_pad.
double pad_elastic_force(const PadParams& p, int n, double pen_m);
// Eq. 14 for one of n points; sets *bottomed when p is past the law's range.
double pad_vertical_force(const PadParams& p, int n, double pen_m, double pen_rate_m_s, bool* bottomed);

class PadContact {
public:
    struct PointForce {
        Vec2 pos;      // world position of the sole point
        Vec2 force;    // ground on foot (f_x, f_z)
    };

    // points_local: sole points in the foot frame, relative to the foot CoM.
    PadContact(const PadParams& params, std::vector<Vec2> points_local);

    struct Contact {
        bool bottomed = false;     // a point past Eq. 14's range (kPadEq14Fraction)
        double max_pen_m = 0.0;    // deepest point, 0 when clear
    };
    // Forces for the foot's CoM state (c, th, v, w); updates the anchors.
    Contact evaluate(const Vec2& c, double th, const Vec2& v, double w, std::vector<PointForce>& out);
    // Largest geometric penetration over the points (0 when clear).
    double max_penetration(const Vec2& c, double th) const;
    int points() const { return static_cast<int>(pts_.size()); }

private:
    struct Point {
        Vec2 local;
        bool anchored = false;
        double x_anchor = 0.0;
    };
    PadParams p_;
    std::vector<Point> pts_;
};

}  // namespace plant
