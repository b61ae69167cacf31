// The oscillator drive as a controller (src/locomotion/group_drive.hpp): one tick per physics step whatever the
// number of modules, every module's two targets read from it, and a divergence that freezes the commands.
#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "locomotion/group_drive.hpp"
#include "modloco/world.hpp"

using namespace modloco;

namespace {
std::unique_ptr<World> three_modules(Scenario& s) {
  s.world.solver = "step";
  auto w = std::make_unique<World>(s);
  for (int m = 0; m < 3; ++m) w->add_module(0.1 * m, 0, 0, false, Mode::external);
  return w;
}
}  // namespace

TEST(GroupDrive, TicksOncePerStepAndSetsEveryModulesTargets) {
  Scenario s;
  auto pw = three_modules(s);
  World& w = *pw;
  std::vector<std::uint64_t> ticks;
  double phase = 0;
  auto drive = std::make_shared<detail::GroupDrive>(
      [&](std::uint64_t i) {
        ticks.push_back(i);
        phase = 0.01 * static_cast<double>(i + 1);
        return true;
      },
      [&](std::size_t k) { return phase * static_cast<double>(k + 1); });
  for (int m = 0; m < 3; ++m) w.set_controller(m, drive);
  for (int i = 0; i < 5; ++i) w.step();
  ASSERT_EQ(ticks, (std::vector<std::uint64_t>{0, 1, 2, 3, 4}));
  const WorldState st = w.state();
  for (int m = 0; m < 3; ++m)
    for (int a = 0; a < 2; ++a) EXPECT_DOUBLE_EQ(st.modules[m].target[a], 0.05 * (2 * m + a + 1)) << m << a;
  EXPECT_FALSE(drive->diverged());
}

TEST(GroupDrive, TargetsAreClampedToTheJointLimitLikeTheSetters) {
  Scenario s;
  auto pw = three_modules(s);
  World& w = *pw;
  auto drive = std::make_shared<detail::GroupDrive>([](std::uint64_t) { return true; },
                                                    [](std::size_t k) { return k % 2 ? 9.0 : -9.0; });
  for (int m = 0; m < 3; ++m) w.set_controller(m, drive);
  w.step();
  const WorldState st = w.state();
  for (int m = 0; m < 3; ++m) {
    EXPECT_DOUBLE_EQ(st.modules[m].target[0], -s.module.joint_limit);
    EXPECT_DOUBLE_EQ(st.modules[m].target[1], s.module.joint_limit);
  }
}

TEST(GroupDrive, ADivergenceLeavesTheCommandsAndStopsTicking) {
  Scenario s;
  auto pw = three_modules(s);
  World& w = *pw;
  int calls = 0;
  double x = 0;
  auto drive = std::make_shared<detail::GroupDrive>(
      [&](std::uint64_t i) {
        ++calls;
        if (i == 3) return false;
        x = 0.1 * static_cast<double>(i + 1);
        return true;
      },
      [&](std::size_t) { return x; });
  for (int m = 0; m < 3; ++m) w.set_controller(m, drive);
  for (int i = 0; i < 6; ++i) w.step();
  EXPECT_TRUE(drive->diverged());
  EXPECT_EQ(calls, 4);
  const WorldState st = w.state();
  for (int m = 0; m < 3; ++m) EXPECT_DOUBLE_EQ(st.modules[m].target[1], 0.3 * 1.0) << m;
}
