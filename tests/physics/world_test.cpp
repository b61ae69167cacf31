// The module in its world: geometry, mass, motors, body counts, docking in the physics, explosions.
#include <gtest/gtest.h>

#include "modloco/world.hpp"

using namespace modloco;

namespace {
Scenario quiet() {
  Scenario s;
  s.wander.increment = 0;
  s.wander.reverse_probability = 0;
  return s;
}
}  // namespace

TEST(World, BodyCountWithoutLegsHasNoWheelBodies) {
  World w(quiet());
  w.add_module(0, 0, 0, true);
  EXPECT_EQ(w.body_count(), 4);
  w.add_module(0.2, 0, 0, false);
  EXPECT_EQ(w.body_count(), 6);  // two boxes only: no wheel body exists, disabled or not
  w.add_module(-0.2, 0, 0, false);
  EXPECT_EQ(w.body_count(), 8);
  EXPECT_THROW(w.body(1, Part::wheel_left), std::out_of_range);
}

TEST(World, GeometryAndMass) {
  World w(quiet());
  w.add_module(0.1, 0.05, 0, false);
  w.add_module(-0.1, -0.1, kPi / 2, true);
  EXPECT_NEAR(w.module_mass(0), 0.024, 1e-12);
  EXPECT_NEAR(w.module_mass(1), 0.024 + 2 * Scenario{}.module.wheel_mass, 1e-12);
  Vec3 c, n;
  w.face_world(0, Face::long_rear, c, n);
  EXPECT_NEAR(c[0], 0.1 - 0.02, 1e-12);
  EXPECT_NEAR(n[0], -1, 1e-12);
  w.face_world(0, Face::short_front, c, n);
  EXPECT_NEAR(c[0], 0.1 + 0.04, 1e-12);
  EXPECT_NEAR(c[2], 0.01, 1e-12);  // resting on the ground without legs
  w.face_world(1, Face::short_front, c, n);
  EXPECT_NEAR(c[1], -0.1 + 0.04, 1e-12);  // heading +y
  EXPECT_NEAR(n[1], 1, 1e-12);
  EXPECT_NEAR(c[2], Scenario{}.module.wheel_radius, 1e-12);  // carried by the wheels
  // centre of mass of module 0 alone: 16 g at x=0.1, 8 g at x=0.13
  EXPECT_NEAR(w.centre_of_mass({0})[0], (0.016 * 0.1 + 0.008 * 0.13) / 0.024, 1e-12);
}

TEST(World, MotorReachesItsTarget) {
  World w(quiet());
  w.add_module(0, 0, 0, false, Mode::external);
  w.set_passive(0, false);
  w.set_joint_target(0, 0, 0.6);
  w.advance_to(0.3);
  EXPECT_NEAR(w.joint_angle(0, 0), 0.6, 0.01);
  w.set_joint_target(0, 0, -0.4);
  w.set_joint_target(0, 1, 0.5);  // positive pitch lifts the short part off the ground
  w.advance_to(0.6);
  EXPECT_NEAR(w.joint_angle(0, 0), -0.4, 0.01);
  EXPECT_NEAR(w.joint_angle(0, 1), 0.5, 0.01);
  // targets beyond the stops are clamped inside them
  w.set_joint_target(0, 0, 3.0);
  w.advance_to(1.0);
  EXPECT_LE(w.joint_angle(0, 0), Scenario{}.module.joint_limit + 0.02);
  EXPECT_FALSE(w.exploded());
}

TEST(World, PassiveJointIsFree) {
  World w(quiet());
  w.add_module(0, 0, 0, false, Mode::external);
  w.set_passive(0, true);
  w.set_joint_target(0, 1, -1.0);  // ignored while passive
  w.advance_to(0.3);
  EXPECT_NEAR(w.joint_angle(0, 1), 0.0, 0.02);
}

// seed §2.2.1: with kp = 40 and 5 N m a motor lifts five modules against gravity in about 0.1 s
// A group's joints must carry the group: with ODE's exact solver the chain is lifted as the seed says. The iterative
// quickstep at 20 iterations cannot (it sags to 0.16 rad of 0.3; docs/model.md), so locomotion uses "step".
TEST(World, MotorLiftsFiveModules) {
  Scenario s = quiet();
  s.world.solver = "step";
  World w(s);
  for (int i = 0; i < 6; ++i) w.add_module(0.07 * i, 0, 0, false, Mode::external);
  for (int i = 0; i + 1 < 6; ++i) w.attach(i, Face::short_front, i + 1, Face::long_rear);
  w.pin(0);
  for (int i = 0; i < 6; ++i) w.set_passive(i, false);  // the load is rigid: every joint holds zero
  w.advance_to(0.2);
  const double tip_before = w.body(5, Part::short_part).pose.pos[2];
  const double target = 0.3;  // raise the chain by 0.3 rad
  w.set_joint_target(0, 1, target);
  double reached = -1;
  const double t0 = w.time();
  while (w.time() < t0 + 0.5) {
    w.step();
    if (reached < 0 && std::abs(w.joint_angle(0, 1) - target) < 0.02) reached = w.time() - t0;
  }
  const double tip_after = w.body(5, Part::short_part).pose.pos[2];
  ASSERT_FALSE(w.exploded()) << w.explosion();
  RecordProperty("lift_time_s", std::to_string(reached));
  EXPECT_GT(reached, 0) << "never reached the target";
  EXPECT_LT(reached, 0.2) << "seed: about 0.1 s";
  EXPECT_NEAR(w.joint_angle(0, 1), target, 0.02);
  // five modules of 6 cm raised by 0.3 rad: the tip goes up by about 0.33 m * sin(0.3)
  EXPECT_GT(tip_after - tip_before, 0.08);
}

TEST(World, HeadOnModulesDockAndStopTheirWheels) {
  World w(quiet());
  w.add_module(0, 0, 0, true);
  w.add_module(0.16, 0, kPi, true);
  w.advance_to(2.0);
  ASSERT_EQ(w.docks().size(), 1u);
  const Dock& d = w.docks()[0];
  EXPECT_EQ(d.a.module, 0);
  EXPECT_EQ(d.b.module, 1);
  EXPECT_EQ(d.a.face, Face::short_front);
  EXPECT_EQ(d.b.face, Face::short_front);
  EXPECT_GT(d.time, 0.1);
  // after the switching time both are in mode 2 with their wheels commanded to zero and at rest
  w.advance_to(d.time + Scenario{}.dock.switch_time + 1.0);
  for (int m = 0; m < 2; ++m) {
    EXPECT_EQ(w.mode(m), Mode::external);
    EXPECT_EQ(w.wheel_command(m, 0), 0.0);
    EXPECT_EQ(w.wheel_command(m, 1), 0.0);
    EXPECT_LT(norm(w.body(m, Part::long_part).linvel), 0.01);
  }
  // the dock holds: the face centres stay together
  Vec3 c1, n1, c2, n2;
  w.face_world(0, Face::short_front, c1, n1);
  w.face_world(1, Face::short_front, c2, n2);
  EXPECT_LT(norm(c2 - c1), 0.004);
  EXPECT_FALSE(w.exploded());
}

TEST(World, MisalignedModulesCollideWithoutDocking) {
  World w(quiet());
  // one centimetre of lateral offset: the faces overlap, but l > l_max = 0.4 cm
  w.add_module(0, 0, 0, true);
  w.add_module(0.16, 0.01, kPi, true);
  w.advance_to(1.5);
  EXPECT_EQ(w.docks().size(), 0u);
  EXPECT_GT(w.docking_stats().tested, 0u);
  EXPECT_GT(w.docking_stats().refused_l, 0u);
  EXPECT_EQ(w.mode(0), Mode::wander);
  // with a loose l_max the same approach docks
  Scenario loose = quiet();
  loose.dock.l_max_cm = 1.5;
  World w2(loose);
  w2.add_module(0, 0, 0, true);
  w2.add_module(0.16, 0.01, kPi, true);
  w2.advance_to(1.5);
  EXPECT_EQ(w2.docks().size(), 1u);
}

TEST(World, AttachRefusesATakenFace) {
  World w(quiet());
  for (int i = 0; i < 3; ++i) w.add_module(0.1 * i, 0, 0, false);
  w.attach(0, Face::short_front, 1, Face::long_rear);
  EXPECT_THROW(w.attach(2, Face::long_rear, 0, Face::short_front), std::invalid_argument);
  EXPECT_THROW(w.attach(0, Face::short_top, 1, Face::short_top), std::invalid_argument);  // already docked pair
  EXPECT_THROW(w.attach(1, Face::short_top, 1, Face::long_top), std::invalid_argument);
}

TEST(World, SpeedThresholdFlagsExplosionAndStops) {
  Scenario s = quiet();
  s.world.explode_speed = 0.01;  // a wandering module at 5 cm/s is "runaway" for this test
  World w(s);
  w.add_module(0, 0, 0, true);
  w.advance_to(2.0);
  EXPECT_TRUE(w.exploded());
  EXPECT_NE(w.explosion().find("explode_speed"), std::string::npos) << w.explosion();
  const auto steps = w.steps();
  w.advance_to(3.0);
  EXPECT_EQ(w.steps(), steps);  // stopped cleanly
}

TEST(World, InterpenetratingStartIsFlaggedNotCrashed) {
  Scenario s = quiet();
  s.world.contact_erp = 1.0;
  s.world.contact_cfm = 0.0;
  s.world.explode_speed = 5;
  World w(s);
  for (int i = 0; i < 4; ++i) w.add_module(0.001 * i, 0, 0.3 * i, false);  // all in the same place
  w.advance_to(1.0);
  EXPECT_TRUE(w.exploded());
}
