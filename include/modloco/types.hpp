#pragma once
/// Small value types shared by every part of modloco. SI units unless a name says otherwise.
#include <array>
#include <cmath>

namespace modloco {

inline constexpr double kPi = 3.14159265358979323846;

/// a point or a vector (m, m/s, rad/s, ...)
using Vec3 = std::array<double, 3>;
/// a unit quaternion, (w, x, y, z) as ODE orders it
using Quat = std::array<double, 4>;

/// position (m) and orientation of a rigid body in the world frame
struct Pose {
  Vec3 pos{0, 0, 0};
  Quat q{1, 0, 0, 0};
};

inline Vec3 operator+(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3 operator-(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3 operator*(double s, const Vec3& a) { return {s * a[0], s * a[1], s * a[2]}; }
inline double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double norm(const Vec3& a) { return std::sqrt(dot(a, a)); }

/// rotate v by the unit quaternion q
inline Vec3 rotate(const Quat& q, const Vec3& v) {
  const Vec3 u{q[1], q[2], q[3]};
  const Vec3 t = 2.0 * cross(u, v);
  return v + q[0] * t + cross(u, t);
}
/// quaternion product a*b (apply b, then a)
inline Quat qmul(const Quat& a, const Quat& b) {
  return {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
          a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
          a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
          a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
}
inline Quat qconj(const Quat& q) { return {q[0], -q[1], -q[2], -q[3]}; }
/// rotation of `angle` (rad) about the unit axis `axis`
inline Quat qaxis(const Vec3& axis, double angle) {
  const double s = std::sin(angle / 2);
  return {std::cos(angle / 2), axis[0] * s, axis[1] * s, axis[2] * s};
}
/// pose composition: `rel` expressed in the frame of `base`
inline Pose compose(const Pose& base, const Pose& rel) {
  return {base.pos + rotate(base.q, rel.pos), qmul(base.q, rel.q)};
}
/// the pose of `p` expressed in the frame of `base`
inline Pose relative(const Pose& base, const Pose& p) {
  const Quat ib = qconj(base.q);
  return {rotate(ib, p.pos - base.pos), qmul(ib, p.q)};
}

}  // namespace modloco
