#pragma once
// Internal: the ODE handles behind a World, for the benchmark that steps the identical scene with a bare ODE
// loop. Not installed; nothing in the library's public headers names an ODE type.
#include <ode/ode.h>

#include "modloco/world.hpp"

namespace modloco::detail {

struct WorldAccess {
  static dWorldID ode_world(World& w);
  static dSpaceID ode_space(World& w);
};

}  // namespace modloco::detail
