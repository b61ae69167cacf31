#pragma once
// The Brownian wanderer (seed §2.2.3) as a controller: each step it advances the module's random walk (kept in
// the world's state, so a saved world wanders on exactly as it would have) and drives the wheels at its speeds.
#include <vector>

#include "modloco/controller.hpp"
#include "modloco/params.hpp"
#include "modloco/world.hpp"

namespace modloco {

class Wanderer : public Controller {
 public:
  /// the walks live in `modules` (ModuleState::wander), one per module
  Wanderer(const WanderParams& p, double wheel_radius, std::vector<ModuleState>& modules)
      : p_(p), radius_(wheel_radius), modules_(modules) {}
  void act(const Observation& obs, Controls& out) override;

 private:
  const WanderParams& p_;
  double radius_;
  std::vector<ModuleState>& modules_;
};

}  // namespace modloco
