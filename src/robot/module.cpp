// Module blueprint: where the faces are, which box side a contact point lies on.
#include "modloco/module.hpp"

#include <cmath>

namespace modloco {

namespace {
constexpr std::array<std::string_view, kFaces> kNames = {"short_front", "short_left", "short_right", "short_top",
                                                          "short_bottom", "long_top", "long_bottom", "long_rear"};
struct FaceDef {
  Part part;
  int axis;
  int sign;
};
constexpr std::array<FaceDef, kFaces> kDefs = {{{Part::short_part, 0, +1},
                                                {Part::short_part, 1, +1},
                                                {Part::short_part, 1, -1},
                                                {Part::short_part, 2, +1},
                                                {Part::short_part, 2, -1},
                                                {Part::long_part, 2, +1},
                                                {Part::long_part, 2, -1},
                                                {Part::long_part, 0, -1}}};
}  // namespace

std::string_view face_name(Face f) { return kNames[static_cast<int>(f)]; }

int face_from_name(std::string_view name) {
  for (int i = 0; i < kFaces; ++i)
    if (kNames[i] == name) return i;
  return -1;
}

Vec3 half_extents(const ModuleParams& m, Part part) {
  const double len = part == Part::long_part ? m.long_length : m.short_length;
  return {len / 2, m.width / 2, m.height / 2};
}

FaceGeometry face_geometry(const ModuleParams& m, Face f) {
  const FaceDef& d = kDefs[static_cast<int>(f)];
  const Vec3 h = half_extents(m, d.part);
  Vec3 n{0, 0, 0};
  n[d.axis] = d.sign;
  Vec3 c{0, 0, 0};
  c[d.axis] = d.sign * h[d.axis];
  return {d.part, n, c};
}

int face_at(const ModuleParams& m, Part part, const Vec3& p) {
  if (part != Part::long_part && part != Part::short_part) return -1;
  const Vec3 h = half_extents(m, part);
  // the box side nearest the point: largest coordinate relative to the half extent
  int axis = 0;
  double best = -1;
  for (int k = 0; k < 3; ++k) {
    const double r = std::abs(p[k]) / h[k];
    if (r > best) {
      best = r;
      axis = k;
    }
  }
  const int sign = p[axis] >= 0 ? +1 : -1;
  for (int i = 0; i < kFaces; ++i)
    if (kDefs[i].part == part && kDefs[i].axis == axis && kDefs[i].sign == sign) return i;
  return -1;
}

int face_facing(Part part, const Vec3& d) {
  if (part != Part::long_part && part != Part::short_part) return -1;
  // the box side whose outward normal is closest to d: d's largest component, by its sign
  int axis = 0;
  for (int k = 1; k < 3; ++k)
    if (std::abs(d[k]) > std::abs(d[axis])) axis = k;
  if (!(std::abs(d[axis]) > 0)) return -1;  // no direction (or NaN): no face
  const int sign = d[axis] > 0 ? +1 : -1;
  for (int i = 0; i < kFaces; ++i)
    if (kDefs[i].part == part && kDefs[i].axis == axis && kDefs[i].sign == sign) return i;
  return -1;
}

double body_mass(const ModuleParams& m) {
  return m.density * m.width * m.height * (m.long_length + m.short_length);
}

}  // namespace modloco
