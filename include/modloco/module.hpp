#pragma once
/// The module blueprint (seed §2.2): parts, docking faces, modes. Pure geometry, no physics engine.
#include <array>
#include <string_view>

#include "modloco/params.hpp"
#include "modloco/types.hpp"

namespace modloco {

/// the rigid bodies of a module; wheels exist only in modules built with legs
enum class Part : int { long_part = 0, short_part = 1, wheel_left = 2, wheel_right = 3 };
inline constexpr int kParts = 4;

/// activity mode, as the seed's Module::setMode: 0 wander, 1 switching (docked, braking), 2 external control
enum class Mode : int { wander = 0, switching = 1, external = 2 };

/// the eight docking faces; numbers and names are stable (they appear in world files)
enum class Face : int {
  short_front = 0,   ///< short part, +x (away from the joint)
  short_left = 1,    ///< short part, +y
  short_right = 2,   ///< short part, -y
  short_top = 3,     ///< short part, +z
  short_bottom = 4,  ///< short part, -z
  long_top = 5,      ///< long part, +z
  long_bottom = 6,   ///< long part, -z
  long_rear = 7,     ///< long part, -x (away from the joint)
};
inline constexpr int kFaces = 8;

/// stable name of a face ("short_front", ...)
std::string_view face_name(Face f);
/// face of a name, or -1 when unknown
int face_from_name(std::string_view name);

/// a face in its part's frame: the part it sits on, its outward unit normal and its centre (m)
struct FaceGeometry {
  Part part;
  Vec3 normal;
  Vec3 centre;
};
/// geometry of face `f` for modules of these dimensions
FaceGeometry face_geometry(const ModuleParams& m, Face f);

/// the face a contact point (in the part's frame, m) lies on, or -1 when it is on a side without a dock
/// (the joint side, the wheel sides of the long part)
int face_at(const ModuleParams& m, Part part, const Vec3& local_point);

/// the face on the box side whose outward normal lies closest to the direction `local_dir` (in the part's frame,
/// any length), or -1 when that side has no dock or the direction is zero: the face a contact is credited to under
/// dock.face_rule = "normal", with the contact normal pointing out of the part (docs/model.md, "Docking")
int face_facing(Part part, const Vec3& local_dir);

/// half extents (m) of a box part
Vec3 half_extents(const ModuleParams& m, Part part);

/// mass of the two boxes (kg): density x volume; 24 g with the seed's values
double body_mass(const ModuleParams& m);

}  // namespace modloco
