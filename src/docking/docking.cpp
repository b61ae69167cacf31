// The docking tests. l is computed as the norm of p's component in face 1's plane, which equals
// |p| sin(acos(d/|p|)) without the acos, and stays exact when p is tiny.
#include "modloco/docking.hpp"

#include <algorithm>
#include <cmath>

namespace modloco {

DockMeasure measure_docking(const Vec3& c1, const Vec3& n1, const Vec3& c2, const Vec3& n2, const DockParams& p) {
  DockMeasure m{};
  const Vec3 d = c2 - c1;
  m.d = dot(n1, d);
  m.l = norm(d - m.d * n1);
  m.delta = std::acos(std::clamp(dot(n1, n2), -1.0, 1.0));
  m.d_ok = m.d <= p.d_max_cm * 0.01;
  m.l_ok = m.l <= p.l_max_cm * 0.01;
  m.delta_ok = std::abs(m.delta - kPi) < p.delta_max_deg * kPi / 180;
  return m;
}

}  // namespace modloco
