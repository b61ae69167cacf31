// The Brownian wanderer as a controller.
#include "control/wanderer.hpp"

#include "modloco/wander.hpp"

namespace modloco {

void Wanderer::act(const Observation& obs, Controls& out) {
  WanderState& s = modules_[static_cast<std::size_t>(obs.module())].wander;
  wander_advance(p_, s, obs.dt());
  out.wheel = {s.left / radius_, s.right / radius_};
  out.passive = true;
}

}  // namespace modloco
