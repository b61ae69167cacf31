#pragma once
// The oscillator drive of a moving group as a controller (docs/architecture.md, "Controllers and sensors"): one
// controller set on every module of the group. Once per physics step, when the World asks for the first driven
// module's controls, `tick(i)` advances the oscillators (i counts the steps taken under this controller, from 0) and
// may say they diverged; each module's joint targets are then `target(k)`, k = 2 module + axis. Off-line evaluation
// (gait.cpp) and on-line learning (src/learn) drive their groups through it.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <utility>

#include "modloco/controller.hpp"

namespace modloco::detail {

class GroupDrive final : public Controller {
 public:
  /// false: the oscillators diverged; the commands are then left as they were, and tick is not called again
  using Tick = std::function<bool(std::uint64_t step)>;
  using Target = std::function<double(std::size_t k)>;

  GroupDrive(Tick tick, Target target) : tick_(std::move(tick)), target_(std::move(target)) {}

  void act(const Observation& obs, Controls& out) override {
    if (diverged_) return;
    if (obs.time() != last_time_) {  // the first module of a new step
      last_time_ = obs.time();
      if (!tick_(steps_++)) {
        diverged_ = true;
        return;
      }
    }
    const auto k = static_cast<std::size_t>(2 * obs.module());
    out.target = {target_(k), target_(k + 1)};
  }
  bool diverged() const { return diverged_; }

 private:
  Tick tick_;
  Target target_;
  std::uint64_t steps_ = 0;
  double last_time_ = std::numeric_limits<double>::quiet_NaN();
  bool diverged_ = false;
};

}  // namespace modloco::detail
