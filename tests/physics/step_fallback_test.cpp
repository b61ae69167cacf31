// world.step_fallback (docs/model.md, "When the exact solver fails"): a step in which ODE's exact solver
// reports a failure is redone from its start with quickstep, and nothing else changes.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "modloco/assembly.hpp"
#include "modloco/world.hpp"
#include "modloco/world_file.hpp"

using namespace modloco;

namespace {

const std::string kFailure = std::string(MODLOCO_SOURCE_DIR) + "/data/worlds/exact-solver-failure.json";

// the setting of the run the world file comes from (data/worlds/README.md)
Scenario failing_setting(const std::string& fallback) {
  Scenario s;
  s.world.model = "fast";
  s.dock.d_max_cm = 0.5;
  s.dock.l_max_cm = 0.4;
  s.dock.delta_max_deg = 15;
  s.world.step_fallback = fallback;
  return s;
}

double fastest_body(const World& w) {
  double v = 0;
  for (int m = 0; m < w.module_count(); ++m)
    for (Part p : {Part::long_part, Part::short_part}) {
      const Vec3 u = w.body(m, p).linvel;
      v = std::max(v, std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]));
    }
  return v;
}

}  // namespace

TEST(StepFallback, AFailedExactStepIsRedoneWithQuickstepInsteadOfExploding) {
  const WorldState st = load_world_file(kFailure);
  {  // the failure itself, kept: the file's next step still makes the exact solver fail, and the world explodes
    World w(failing_setting("none"), st);
    ASSERT_EQ(w.model().solver, Solver::step);
    ASSERT_LT(fastest_body(w), 0.1);
    w.step();
    ASSERT_GT(w.solver_messages(), 0u) << "the file no longer makes the exact solver fail: it tests nothing";
    EXPECT_EQ(w.solver_fallbacks(), 0u);
    EXPECT_TRUE(w.exploded());
  }
  World w(failing_setting("quickstep"), st);
  w.step();
  EXPECT_GT(w.solver_messages(), 0u);  // still counted: locomotion's honesty check refuses such a run
  EXPECT_EQ(w.solver_fallbacks(), 1u);
  EXPECT_FALSE(w.exploded()) << w.explosion();
  EXPECT_LT(fastest_body(w), 1.0);  // a jolt of a few tenths of a m/s (the wanderers run at 0.05 m/s)
  // and the run goes on: half a second later the group is back near rest
  for (int k = 0; k < 25; ++k) w.step();
  EXPECT_FALSE(w.exploded()) << w.explosion();
  EXPECT_LT(fastest_body(w), 1.0);
}

// where the exact solver does not fail, the fallback changes no bit
TEST(StepFallback, ChangesNothingWhereTheExactSolverSucceeds) {
  Scenario a = failing_setting("quickstep");
  a.assembly.modules = 6;
  a.assembly.seed = 3;
  Scenario b = a;
  b.world.step_fallback = "none";
  auto wa = make_assembly_world(a);
  auto wb = make_assembly_world(b);
  wa->advance_to(20);
  wb->advance_to(20);
  ASSERT_EQ(wa->solver_messages(), 0u);
  EXPECT_EQ(wa->solver_fallbacks(), 0u);
  EXPECT_EQ(wa->docks().size(), wb->docks().size());
  for (int m = 0; m < wa->module_count(); ++m)
    for (Part p : {Part::long_part, Part::short_part}) {
      const BodyState x = wa->body(m, p), y = wb->body(m, p);
      EXPECT_EQ(x.pose.pos, y.pose.pos);
      EXPECT_EQ(x.pose.q, y.pose.q);
      EXPECT_EQ(x.linvel, y.linvel);
    }
}
