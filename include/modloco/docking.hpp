#pragma once
/// The three docking tests of seed §2.2.2, as pure geometry so each boundary can be tested exactly.
#include "modloco/params.hpp"
#include "modloco/types.hpp"

namespace modloco {

/// measures of two faces about to dock: face 1 (c1, n1) and face 2 (c2, n2), world frame
struct DockMeasure {
  double d;      ///< n1 . p with p = c2 - c1: separation along face 1's normal (m)
  double l;      ///< |p| sin(gamma): distance of c2's projection on face 1's plane from c1 (m)
  double delta;  ///< acos(n1 . n2): angle between the normals (rad); pi means facing each other
  bool d_ok, l_ok, delta_ok;
  bool accepted() const { return d_ok && l_ok && delta_ok; }
};

/// evaluate d <= d_max, l <= l_max and |delta - pi| < delta_max
DockMeasure measure_docking(const Vec3& c1, const Vec3& n1, const Vec3& c2, const Vec3& n2, const DockParams& p);

}  // namespace modloco
