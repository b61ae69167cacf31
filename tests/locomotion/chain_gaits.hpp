#pragma once
// A straight chain of legless modules and a travelling-wave harmonic gait for it, shared by the locomotion tests
// (gait_test.cpp, stop_on_reject_test.cpp).
#include <cmath>
#include <vector>

#include "modloco/group.hpp"
#include "modloco/locomotion.hpp"

namespace locomotion_test {

// a straight chain of legless modules built by hand, stood on the ground
inline modloco::WorldState chain_group(int n) {
  using namespace modloco;
  Scenario s;
  s.world.solver = "step";
  World w(s);
  for (int i = 0; i < n; ++i) w.add_module(0.07 * i, 0, 0, false, Mode::external);
  for (int i = 0; i + 1 < n; ++i) w.attach(i, Face::short_front, i + 1, Face::long_rear);
  w.advance_to(0.2);
  w.canonicalise();
  return stand_group(s.module, w.state());
}

// a harmonic gait: every pitch joint swings with amplitude a (rad) at phase lag `lag` (rad) per module, yaw still
inline std::vector<double> travelling_wave(int n, double a, double lag, double limit) {
  // genes per oscillator: A/(limit - |x~|), phi/(2 pi), (x~ + pi/4)/(pi/2)
  std::vector<double> g;
  for (int m = 0; m < n; ++m)
    for (int axis = 0; axis < 2; ++axis) {
      const double amp = axis == 1 ? a : 0;
      g.push_back(amp / limit);
      g.push_back(std::fmod(m * lag / (2 * modloco::kPi) + 10, 1.0));
      g.push_back(0.5);  // x~ = 0
    }
  return g;
}

}  // namespace locomotion_test
