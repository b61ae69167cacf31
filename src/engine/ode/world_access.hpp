#pragma once
// Internal: the ODE handles behind a World, for the benchmark that steps the identical scene with a bare ODE
// loop. Not installed; nothing in the library's public headers names an ODE type.
#include <ode/ode.h>

#include "modloco/world.hpp"

namespace modloco::detail {

struct WorldAccess {
  static dWorldID ode_world(World& w);
  /// the modules' geoms (reference model: and the ground and wall)
  static dSpaceID ode_space(World& w);
  /// fast model: the ground and wall, kept apart from the modules' geoms; reference model: nullptr
  static dSpaceID env_space(World& w);
  /// fast model: the surface speed (m/s) a wheel geom's contacts are driven at now; 0 for other geoms
  static double wheel_surface_speed(World& w, dGeomID g);
};

}  // namespace modloco::detail
