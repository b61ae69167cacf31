// The dock mode machine as a controller.
#include "control/dock_modes.hpp"

#include <algorithm>

namespace modloco {

void DockModes::act(const Observation& obs, Controls& out) {
  const auto m = static_cast<std::size_t>(obs.module());
  ModuleState& s = modules_[m];
  s.mode_time += obs.dt();
  if (s.mode == Mode::switching && s.mode_time >= sc_.dock.switch_time) {
    // docked and braked: hold the joints where they are, from now on under external control
    s.mode = Mode::external;
    s.mode_time = 0;
    s.passive = false;
    s.target = {obs.joint_angle(0), obs.joint_angle(1)};
  }
  out.target = s.target;
  out.wheel = {0, 0};
  out.passive = true;
  if (s.mode == Mode::wander) {
    wanderer_.act(obs, out);
  } else if (s.mode == Mode::external) {
    out.wheel = s.wheel_speed;
    out.passive = s.passive;
    if (m < external_.size() && external_[m]) {
      external_[m]->act(obs, out);
      // what the controller commands stays in force, as the World's setters' commands do
      const double lim = sc_.module.joint_limit;
      for (double& t : out.target) t = std::clamp(t, -lim, lim);
      s.target = out.target;
      s.wheel_speed = out.wheel;
      s.passive = out.passive;
    }
  }
}

void DockModes::docked(int m) {
  ModuleState& s = modules_[static_cast<std::size_t>(m)];
  if (s.mode == Mode::wander) {
    s.mode = Mode::switching;
    s.mode_time = 0;
  }
}

void DockModes::set_external(int m, std::shared_ptr<Controller> c) {
  const auto i = static_cast<std::size_t>(m);
  if (external_.size() <= i) external_.resize(i + 1);
  external_[i] = std::move(c);
}

}  // namespace modloco
