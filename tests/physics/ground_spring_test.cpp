// world.ground_spring / world.ground_damper: the ground as a spring and damper per contact point in physical units
// (docs/locomotion.md, "A softer ground"): the compiled ERP/CFM, a group that sinks into a soft ground by the same
// depth at the full and at half the step, and what the scenario refuses.
#include <gtest/gtest.h>

#include <string>

#include "modloco/config.hpp"
#include "modloco/model.hpp"
#include "modloco/optim/gait_problem.hpp"
#include "modloco/world.hpp"

using namespace modloco;

namespace {

const std::string kData = std::string(MODLOCO_SOURCE_DIR) + "/data/";

Scenario moving() {
  Scenario s;
  s.world.solver = s.locomotion.solver;
  s.world.arena_radius = s.locomotion.arena_radius;
  s.dock.enabled = false;
  return s;
}

// chain4 stood on the ground with its joints held for 1 s: the centre of mass height at the end (m)
double rest_height(const Scenario& s) {
  const WorldState g = optim::load_gait_group(kData + "groups/chain4.json", Scenario{});
  World w(s, g);
  for (int m = 0; m < w.module_count(); ++m)
    for (int a = 0; a < 2; ++a) w.set_joint_target(m, a, g.modules[m].target[a]);
  while (w.time() < 1.0 - 1e-9) w.step();
  return w.centre_of_mass()[2];
}

}  // namespace

TEST(GroundSpring, TheGroundsErpAndCfmAreThoseOfTheSpringAndDamperAtTheStep) {
  Scenario s;
  const Model stiff = compile_model(s);
  EXPECT_EQ(stiff.ground_erp, s.world.contact_erp);  // off: the contacts' numbers, bit for bit
  EXPECT_EQ(stiff.ground_cfm, s.world.contact_cfm);
  s.world.ground_spring = 1e4;
  s.world.ground_damper = 25;
  for (const double h : {1e-3, 5e-4}) {
    s.world.step = h;
    const Model m = compile_model(s);
    EXPECT_NEAR(m.ground_erp / (h * m.ground_cfm), 1e4, 1e-6);  // kp = erp / (h cfm)
    EXPECT_NEAR((1 - m.ground_erp) / m.ground_cfm, 25, 1e-9);  // kd = (1 - erp) / cfm
    EXPECT_EQ(m.box_erp, s.world.contact_erp);  // the modules' own contacts are left alone
  }
}

// a soft ground carries the group lower; the spring is in N/m, so half the step gives the same depth (with ERP and
// CFM as numbers, the same spring would double at half the step)
TEST(GroundSpring, ASoftGroundCarriesTheGroupLowerByTheSameDepthAtHalfTheStep) {
  const Scenario hard = moving();
  Scenario soft = hard;
  soft.world.ground_spring = 1e3;
  soft.world.ground_damper = 5;
  const double z_hard = rest_height(hard), z_soft = rest_height(soft);
  const double sink = z_hard - z_soft;
  EXPECT_GT(sink, 2e-5) << z_hard << " " << z_soft;  // about 0.94 N over a few contact points of 1 kN/m
  EXPECT_LT(sink, 2e-3);
  Scenario half = soft;
  half.world.step /= 2;
  Scenario half_hard = hard;
  half_hard.world.step /= 2;
  const double sink_half = rest_height(half_hard) - rest_height(half);
  EXPECT_NEAR(sink_half, sink, 0.1 * sink);
  RecordProperty("sink_um", std::to_string(1e6 * sink));
}

TEST(GroundSpring, ADamperWithoutASpringOrASpringOnMujocoIsRefusedByKey) {
  Scenario s;
  s.world.ground_damper = 5;
  try {
    validate(s);
    FAIL() << "a damper without a spring was accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "world.ground_damper");
  }
  s.world.ground_spring = 1e3;
  EXPECT_NO_THROW(validate(s));
  s.world.engine = "mujoco";
  try {
    validate(s);
    FAIL() << "world.ground_spring accepted on MuJoCo";
  } catch (const ConfigError& e) {
    EXPECT_TRUE(e.key() == "world.ground_spring" || e.key() == "world.engine") << e.key();
  }
}
