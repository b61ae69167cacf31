// The MuJoCo backend against the ODE one (docs/mujoco.md, "Validation"): the same group at rest, a joint's step
// response, a dropped group and a sliding group, each on both engines; what world.engine refuses.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "engine/engine.hpp"
#include "modloco/assembly.hpp"
#include "modloco/config.hpp"
#include "modloco/locomotion.hpp"
#include "modloco/model.hpp"
#include "modloco/optim/gait_problem.hpp"
#include "modloco/world.hpp"

using namespace modloco;

namespace {

const std::string kData = std::string(MODLOCO_SOURCE_DIR) + "/data/";

// the scenario a group moves in (locomotion.solver, no docking) on the named engine
Scenario moving(const std::string& engine) {
  Scenario s;
  s.world.solver = s.locomotion.solver;
  s.world.arena_radius = s.locomotion.arena_radius;
  s.dock.enabled = false;
  s.world.engine = engine;
  return s;
}

WorldState chain(int n) {
  return optim::load_gait_group(kData + "groups/chain" + std::to_string(n) + ".json", Scenario{});
}

// the group's modules hold the joint angles they were stood with
void hold(World& w, const WorldState& g) {
  for (int m = 0; m < w.module_count(); ++m)
    for (int a = 0; a < 2; ++a) w.set_joint_target(m, a, g.modules[m].target[a]);
}

double top_speed(const World& w) {
  double v = 0;
  for (int m = 0; m < w.module_count(); ++m)
    for (Part p : {Part::long_part, Part::short_part}) v = std::max(v, norm(w.body(m, p).linvel));
  return v;
}

}  // namespace

// every module's masses and joint angles as ODE's; the parts where ODE has them, up to the docks MuJoCo starts at
// their stops (the shipped groups were stood with docks bent up to 0.1 rad past the seed's +-0.01, which ODE's soft
// stops allow): 14 mm at chain4's far end
TEST(MujocoEngine, TheGroupHasTheSameMassesBodiesAndPoses) {
  if (!mujoco_available()) GTEST_SKIP() << "built without MuJoCo";
  const WorldState g = chain(4);
  World ode(moving("ode"), g), mj(moving("mujoco"), g);
  EXPECT_EQ(mj.body_count(), ode.body_count());
  for (int m = 0; m < 4; ++m) EXPECT_NEAR(mj.module_mass(m), ode.module_mass(m), 1e-12);
  for (int m = 0; m < 4; ++m) {
    for (int a = 0; a < 2; ++a) EXPECT_NEAR(mj.joint_angle(m, a), ode.joint_angle(m, a), 1e-9);  // compiles the model
    for (Part p : {Part::long_part, Part::short_part})
      EXPECT_LT(norm(mj.body(m, p).pose.pos - ode.body(m, p).pose.pos), 0.02) << "module " << m;
  }
  EXPECT_NE(mujoco_model_xml(detail::engine_of(mj)).find("<equality><joint"), std::string::npos);
}

// the group standing with its joints held: on both engines it stays where it is and at rest
TEST(MujocoEngine, AGroupAtRestStaysAtRestOnBothEngines) {
  if (!mujoco_available()) GTEST_SKIP() << "built without MuJoCo";
  for (int n : {4, 8}) {
    const WorldState g = chain(n);
    double z[2];
    int k = 0;
    for (const char* e : {"ode", "mujoco"}) {
      World w(moving(e), g);
      hold(w, g);
      w.advance_to(0.5);
      const Vec3 c0 = w.centre_of_mass();
      w.advance_to(2);
      const Vec3 c1 = w.centre_of_mass();
      EXPECT_LT(norm(c1 - c0), 1e-3) << e << " chain" << n;
      EXPECT_LT(top_speed(w), 5e-3) << e << " chain" << n;
      EXPECT_LT(w.contact_stats().max_depth, 1e-3) << e << " chain" << n;
      z[k++] = c1[2];
    }
    EXPECT_NEAR(z[0], z[1], 5e-4) << "chain" << n << ": resting heights";
  }
}

namespace {
struct Drop {
  double touch = -1;   // time of the first ground contact (s)
  double bounce = 0;   // highest rise of the centre of mass above its lowest point since the first contact (m)
  double rest = 0;     // centre of mass height at the end (m)
  double speed = 0;    // fastest body at the end (m/s)
};
// chain4 lifted by `height` and let fall with its joints held, for `duration` s
Drop drop(const std::string& engine, double height, double duration) {
  WorldState g = chain(4);
  for (ModuleState& m : g.modules)
    for (BodyState& b : m.bodies) b.pose.pos[2] += height;
  World w(moving(engine), g);
  hold(w, g);
  Drop d;
  double low = 1e9;
  while (w.time() < duration - 1e-9) {
    w.step();
    const double z = w.centre_of_mass()[2];
    if (d.touch < 0 && w.contact_stats().ground_box_pairs > 0) d.touch = w.time();
    if (d.touch < 0) continue;
    low = std::min(low, z);
    d.bounce = std::max(d.bounce, z - low);
  }
  d.rest = w.centre_of_mass()[2];
  d.speed = top_speed(w);
  return d;
}
}  // namespace

// chain4 dropped from 3 cm with its joints held lands and comes to rest at its resting height on both engines;
// the impact does not launch it. (With the motors as velocity servos, MuJoCo threw it 0.11 m up within the second and
// it kept bouncing: docs/mujoco.md, "Motors")
TEST(MujocoEngine, ADroppedGroupLandsAndRestsOnBothEngines) {
  if (!mujoco_available()) GTEST_SKIP() << "built without MuJoCo";
  double rest[2];
  int k = 0;
  for (const char* e : {"ode", "mujoco"}) {
    const Drop d = drop(e, 0.03, 1.0);
    EXPECT_GT(d.touch, 0) << e;
    EXPECT_LT(d.bounce, 3e-3) << e;  // ODE 1.1 mm
    EXPECT_LT(d.speed, 5e-3) << e;
    rest[k++] = d.rest;
    RecordProperty(std::string(e) + "_drop", "touch " + std::to_string(1000 * d.touch) + " ms, bounce " +
                                                  std::to_string(1000 * d.bounce) + " mm, rest " +
                                                  std::to_string(1000 * d.rest) + " mm");
  }
  EXPECT_NEAR(rest[0], rest[1], 5e-4) << "resting heights";
}





namespace {
// the group pushed at `speed` along x (or along the diagonal of x and y) with its joints held, on MuJoCo's
// friction cone `cone`: how far its centre of mass slides in 1 s (m)
double slide(const std::string& engine, double speed, bool diagonal = false, const std::string& cone = "elliptic") {
  WorldState g = chain(4);
  const double c = diagonal ? std::sqrt(0.5) : 1.0;
  for (ModuleState& m : g.modules)
    for (BodyState& b : m.bodies) b.linvel = {c * speed, diagonal ? c * speed : 0.0, 0};
  Scenario s = moving(engine);
  s.world.mujoco_cone = cone;
  World w(s, g);
  hold(w, g);
  const Vec3 c0 = w.centre_of_mass();
  w.advance_to(1);
  const Vec3 c1 = w.centre_of_mass();
  return std::hypot(c1[0] - c0[0], c1[1] - c0[1]);
}
}  // namespace

// Coulomb friction mu_body = 0.3 stops a sliding body after v^2 / (2 mu g): 15.3 mm from 0.3 m/s. Both engines'
// cones hold mu along the world's x axis (ODE's pyramid and MuJoCo's elliptic cone agree there).
TEST(MujocoEngine, ASlidingGroupStopsWhereCoulombFrictionSays) {
  if (!mujoco_available()) GTEST_SKIP() << "built without MuJoCo";
  const double v = 0.3, expected = v * v / (2 * 0.3 * 9.81);
  const double o = slide("ode", v), m = slide("mujoco", v);
  EXPECT_NEAR(o, expected, 0.25 * expected);
  EXPECT_NEAR(m, expected, 0.25 * expected);
  RecordProperty("slide_mm", std::to_string(1000 * o) + " / " + std::to_string(1000 * m));
}

// world.mujoco_cone = "pyramidal" gives MuJoCo its pyramid of friction: mu along the contact's two tangent axes
// (the world's x and y on the flat ground), mu / sqrt 2 along their diagonals, so a diagonal slide goes about
// sqrt 2 times as far as on the elliptic cone (mu in every direction); along x the two cones agree. The key is
// absent from the dump at its default, and a name it does not know is refused
TEST(MujocoEngine, ThePyramidalConeHoldsLessFrictionAlongTheDiagonal) {
  Scenario s;
  EXPECT_EQ(dump_toml(s).find("mujoco_cone"), std::string::npos);
  s.world.mujoco_cone = "pyramid";
  EXPECT_THROW(validate(s), ConfigError);
  if (!mujoco_available()) GTEST_SKIP() << "built without MuJoCo";
  const double v = 0.3, expected = v * v / (2 * 0.3 * 9.81);
  const double elliptic = slide("mujoco", v, true), pyramid = slide("mujoco", v, true, "pyramidal");
  EXPECT_NEAR(elliptic, expected, 0.25 * expected);
  EXPECT_NEAR(pyramid / elliptic, std::sqrt(2.0), 0.2);
  EXPECT_NEAR(slide("mujoco", v, false, "pyramidal"), slide("mujoco", v), 0.1 * expected);
  RecordProperty("diagonal_slide_mm", std::to_string(1000 * elliptic) + " / " + std::to_string(1000 * pyramid));
}


// the wall is left out of MuJoCo's collision pass while no part is within 0.5 m of it (as on ODE): chain4 starting
// 0.7 m from a 1 m arena's wall and sliding at 3 m/s towards it (Coulomb would stop it after 1.5 m) still meets the
// wall and stays inside, on both engines
TEST(MujocoEngine, AGroupThatSlidesIntoTheWallIsStoppedByItOnBothEngines) {
  if (!mujoco_available()) GTEST_SKIP() << "built without MuJoCo";
  for (const char* e : {"ode", "mujoco"}) {
    WorldState g = chain(4);
    Scenario s = moving(e);
    s.world.arena_radius = 1.0;
    const Vec3 c = [&] {
      World w(s, g);
      return w.centre_of_mass();
    }();
    for (ModuleState& m : g.modules)
      for (BodyState& b : m.bodies) {
        b.pose.pos = b.pose.pos + Vec3{0.3 - c[0], -c[1], 0};
        b.linvel = {3, 0, 0};
      }
    World w(s, g);
    hold(w, g);
    w.advance_to(1);
    double reach = 0;
    for (int m = 0; m < w.module_count(); ++m)
      for (Part p : {Part::long_part, Part::short_part}) reach = std::max(reach, w.body(m, p).pose.pos[0]);
    EXPECT_LT(reach, s.world.arena_radius) << e;
    EXPECT_GT(reach, s.world.arena_radius - 0.1) << e << ": it reached the wall";
    EXPECT_FALSE(w.exploded()) << e << " " << w.explosion();
  }
}

namespace {
// one module lying on the ground with its long part pinned; the yaw target steps to `target` at t = 0: the time
// (s) until the angle first reaches 90 % of it, and the angle after 0.3 s
std::pair<double, double> step_response(const std::string& engine, double target) {
  World w(moving(engine));
  w.add_module(0, 0, 0, false, Mode::external, 1);
  w.pin(0);
  w.set_passive(0, false);
  w.set_joint_target(0, 0, target);
  w.set_joint_target(0, 1, 0);
  double t90 = -1;
  while (w.time() < 0.3 - 1e-9) {
    w.step();
    if (t90 < 0 && w.joint_angle(0, 0) >= 0.9 * target) t90 = w.time();
  }
  return {t90, w.joint_angle(0, 0)};
}
}  // namespace

// ODE's motor is a velocity constraint kp (target - angle): an exponential of time constant 1 / kp = 25 ms, 90 % at
// ln 10 / kp = 58 ms; MuJoCo's servo follows the same commanded speed. (Before the module's two parts were
// excluded from colliding, the pinned long part, welded to the world, blocked the short one at 0.19 rad.)
TEST(MujocoEngine, AJointStepResponseFollowsTheMotorLawOnBothEngines) {
  if (!mujoco_available()) GTEST_SKIP() << "built without MuJoCo";
  const double expected = std::log(10.0) / Scenario{}.module.kp;
  for (const char* e : {"ode", "mujoco"}) {
    const auto [t90, end] = step_response(e, 0.5);
    EXPECT_NEAR(t90, expected, 0.01) << e;
    EXPECT_NEAR(end, 0.5, 0.01) << e;
    RecordProperty(std::string(e) + "_t90_ms", std::to_string(1000 * t90));
  }
}

// a passive module's motor is off (ODE: its bound is 0; MuJoCo: its constraint is switched off), and once switched
// on it follows the motor law from there
TEST(MujocoEngine, APassiveMotorHoldsNothingAndFollowsOnceSwitchedOnOnBothEngines) {
  if (!mujoco_available()) GTEST_SKIP() << "built without MuJoCo";
  for (const char* e : {"ode", "mujoco"}) {
    World w(moving(e));
    w.add_module(0, 0, 0, false, Mode::external, 1);
    w.pin(0);
    w.set_passive(0, true);
    w.set_joint_target(0, 0, 0.5);
    w.set_joint_target(0, 1, 0);
    w.advance_to(0.1);
    EXPECT_LT(std::abs(w.joint_angle(0, 0)), 0.02) << e << ": a passive motor drove the joint";
    w.set_passive(0, false);
    w.advance_to(0.2);
    EXPECT_GT(w.joint_angle(0, 0), 0.45) << e;  // 0.1 s is 4 time constants of the motor law: 98 %
    EXPECT_LT(w.joint_angle(0, 0), 0.51) << e;
  }
}

// world.engine is a named choice, refused for assembly (which docks at run time), and the MuJoCo engine refuses a
// module or dock once its model is compiled
TEST(MujocoEngine, TheKeyIsValidatedAndAssemblyIsRefused) {
  Scenario s;
  s.world.engine = "bullet";
  try {
    validate(s);
    FAIL() << "an unknown engine was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("world.engine"), std::string::npos) << e.what();
  }
  s.world.engine = "mujoco";
  if (!mujoco_available()) GTEST_SKIP() << "built without MuJoCo";
  validate(s);
  try {
    make_assembly_world(s);
    FAIL() << "assembly ran on MuJoCo";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("world.engine"), std::string::npos) << e.what();
  }
  World w(moving("mujoco"));
  w.add_module(0, 0, 0, false, Mode::external, 1);
  w.step();
  EXPECT_THROW(w.add_module(0.2, 0, 0, false, Mode::external, 2), std::logic_error);
}

// the key is in the dump when it says mujoco, and absent at its default so that ODE runs' files keep their bytes
TEST(MujocoEngine, TheDumpNamesTheEngineOnlyWhenItIsNotOde) {
  Scenario s;
  EXPECT_EQ(dump_toml(s).find("engine"), std::string::npos);
  const std::string hash = config_hash(s);
  s.world.engine = "mujoco";
  EXPECT_NE(dump_toml(s).find("engine = \"mujoco\""), std::string::npos);
  EXPECT_NE(config_hash(s), hash);
  Scenario back;
  apply_toml(back, dump_toml(s), "dump");
  EXPECT_EQ(back.world.engine, "mujoco");
}
