#pragma once
// The dock mode machine (the seed's Module::setMode) as a controller: mode 0 wanders (the Wanderer drives),
// mode 1 brakes after a dock (wheels stopped, joints passive) for dock.switch_time, mode 2 holds the joints where
// they were and from then on obeys external commands: the World's setters and, when one is set, the module's
// own Controller. The modes live in the world's state (ModuleState::mode, mode_time).
#include <memory>
#include <vector>

#include "control/wanderer.hpp"
#include "modloco/controller.hpp"
#include "modloco/params.hpp"
#include "modloco/world.hpp"

namespace modloco {

class DockModes : public Controller {
 public:
  DockModes(const Scenario& sc, std::vector<ModuleState>& modules)
      : sc_(sc), modules_(modules), wanderer_(sc.wander, sc.module.wheel_radius, modules) {}
  /// one step of the module's mode machine; `out` is the actuation of the step
  void act(const Observation& obs, Controls& out) override;
  /// a dock formed on module m: a wandering module starts braking
  void docked(int m);
  /// the controller that drives module m in mode 2 (nullptr: the World's setters alone)
  void set_external(int m, std::shared_ptr<Controller> c);

 private:
  const Scenario& sc_;
  std::vector<ModuleState>& modules_;
  Wanderer wanderer_;
  std::vector<std::shared_ptr<Controller>> external_;  // by module; shorter than the module list when unset
};

}  // namespace modloco
