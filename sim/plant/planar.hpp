// Planar frame helpers shared by the plant and the pad model.
//
// Robot frame: x forward, z up, pitch positive about +y. A body of pitch th
// has its forward axis along fwd(th) and its up axis along up(th); a link
// hangs from its proximal joint along down(th).
#pragma once

#include <Eigen/Dense>
#include <cmath>

namespace plant {

constexpr double kPi = 3.14159265358979323846;

using Vec2 = Eigen::Vector2d;   // robot (x, z)

inline Vec2 fwd(double th) { return Vec2(std::cos(th), -std::sin(th)); }
inline Vec2 up(double th) { return Vec2(std::sin(th), std::cos(th)); }
inline Vec2 down(double th) { return -up(th); }

// A point given in a body frame (along fwd, along up), in the world.
inline Vec2 to_world(const Vec2& c, double th, const Vec2& local) {
    return c + local.x() * fwd(th) + local.y() * up(th);
}

// Velocity of a point at offset r from the CoM of a body turning at wy about +y.
inline Vec2 point_vel(const Vec2& v, double wy, const Vec2& r) {
    return v + wy * Vec2(r.y(), -r.x());
}

}  // namespace plant
