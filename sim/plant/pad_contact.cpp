#include "plant/pad_contact.hpp"
#include "plant/planar.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace plant {

double pad_elastic_force(const PadParams& p, int n, double pen_m) {
    const double t = p.thickness_m;
    const double pc = std::min(pen_m, kPadEq14Fraction * t);
    return p.k0_n_per_m / n * pc * (1.0 + 0.1 * std::tan(kPi * pc / (2.0 * t)));
}

double pad_vertical_force(const PadParams& p, int n, double pen_m, double pen_rate_m_s, bool* bottomed) {
    if (bottomed && pen_m > kPadEq14Fraction * p.thickness_m) *bottomed = true;
    // Hunt-Crossley damping scales with the elastic force, so the force is
    // continuous at touchdown; the clamp at 0 stops the pad pulling the foot
    // down while it separates fast.
    return std::max(0.0, pad_elastic_force(p, n, pen_m) * (1.0 + 1.5 * p.alpha_s_per_m * pen_rate_m_s));
}

PadContact::PadContact(const PadParams& params, std::vector<Vec2> points_local) : p_(params) {
    for (Vec2& l : points_local) pts_.push_back(Point{std::move(l)});
}

PadContact::Contact PadContact::evaluate(const Vec2& c, double th, const Vec2& v, double w,
                                         std::vector<PointForce>& out) {
    out.clear();
    Contact contact;
    const int n = points();
    const double kh = p_.kh_n_per_m / n, bh = p_.bh_ns_per_m / n;
    const Vec2 axis_fwd = fwd(th), axis_up = up(th);   // once per foot, not per point
    for (Point& pt : pts_) {
        const Vec2 r = pt.local.x() * axis_fwd + pt.local.y() * axis_up;
        const Vec2 pos = c + r;
        const Vec2 vel = point_vel(v, w, r);
        const double pen = p_.thickness_m - pos.y();
        if (pen <= 0.0) {
            pt.anchored = false;   // lift-off: the next touchdown ties a new anchor
            continue;
        }
        contact.max_pen_m = std::max(contact.max_pen_m, pen);
        if (!pt.anchored) {
            pt.anchored = true;
            pt.x_anchor = pos.x();
        }
        const double f_z = pad_vertical_force(p_, n, pen, -vel.y(), &contact.bottomed);
        double f_x = -kh * (pos.x() - pt.x_anchor) - bh * vel.x();
        const double limit = p_.friction_mu * f_z;
        if (std::abs(f_x) > limit) {
            // Slip: move the anchor so the spring alone carries the friction
            // limit; sticking resumes once the demand falls below it.
            f_x = std::copysign(limit, f_x);
            pt.x_anchor = pos.x() + f_x / kh;
        }
        out.push_back(PointForce{pos, Vec2(f_x, f_z)});
    }
    return contact;
}

double PadContact::max_penetration(const Vec2& c, double th) const {
    double p_max = 0.0;
    for (const Point& pt : pts_) p_max = std::max(p_max, p_.thickness_m - to_world(c, th, pt.local).y());
    return p_max;
}

}  // namespace plant
