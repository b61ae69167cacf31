// The wall of a reference-model world is collided only while a module is within reach of it (ode_engine.cpp,
// OdeEngine::collide): far from it nothing changes, not a bit, and near it the wall still stops a module.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "engine/ode/wall_switch.hpp"
#include "modloco/locomotion.hpp"
#include "modloco/optim/gait_problem.hpp"
#include "modloco/world.hpp"

using namespace modloco;

namespace {
// restores the default (the wall within reach only) however the test ends
struct AlwaysCollided {
  explicit AlwaysCollided(bool on) { detail::set_walls_always_collided(on); }
  ~AlwaysCollided() { detail::set_walls_always_collided(false); }
};

Evaluation evaluate_fixture(bool walls_always) {
  AlwaysCollided guard(walls_always);
  Scenario s;
  s.locomotion.eval_time = 4;
  s.locomotion.step_checks = 0;
  const std::string data = std::string(MODLOCO_SOURCE_DIR) + "/data/";
  const WorldState group = optim::load_gait_group(data + "groups/chain4.json", s);
  std::ifstream in(data + "gaits/chain4-step-artifact.json");
  const auto j = nlohmann::json::parse(in);
  return evaluate_genes(s, group, parse_encoding(j.at("meta").at("encoding").get<std::string>()),
                        j.at("genes").get<std::vector<double>>());
}

// a wheeled module driving straight at the wall from `start` m inside it; the largest distance from the centre
// its long part reached, and its final pose
struct Drive {
  double r_max = 0;
  Pose end;
};
Drive drive_at_the_wall(bool walls_always, double arena, double start) {
  AlwaysCollided guard(walls_always);
  Scenario s;
  s.world.arena_radius = arena;
  s.dock.enabled = false;
  World w(s);
  w.add_module(arena - start, 0, 0, true, Mode::external);
  w.set_wheel_speed(0, 0, 20);
  w.set_wheel_speed(0, 1, 20);
  Drive d;
  for (double t = 0.1; t <= 8 + 1e-9; t += 0.1) {
    w.advance_to(t);
    const Vec3 p = w.body(0, Part::long_part).pose.pos;
    d.r_max = std::max(d.r_max, std::hypot(p[0], p[1]));
  }
  EXPECT_FALSE(w.exploded());
  d.end = w.body(0, Part::long_part).pose;
  return d;
}
}  // namespace

// chain4 moves about a metre 20 m from the wall: collided or not, the evaluation is the same to the bit
TEST(WallReach, ALocomotionEvaluationIsTheSameWithOrWithoutTheFarWall) {
  const Evaluation always = evaluate_fixture(true), near_only = evaluate_fixture(false);
  EXPECT_GT(always.distance, 0.05);
  EXPECT_EQ(always.rejected, near_only.rejected) << always.reason << " / " << near_only.reason;
  EXPECT_EQ(always.reason, near_only.reason);
  EXPECT_EQ(always.distance, near_only.distance);
  EXPECT_EQ(always.sim_seconds, near_only.sim_seconds);
  EXPECT_EQ(always.max_rise, near_only.max_rise);
  EXPECT_EQ(always.max_vertical_speed, near_only.max_vertical_speed);
  EXPECT_EQ(always.max_airborne, near_only.max_airborne);
  EXPECT_EQ(always.max_depth, near_only.max_depth);
  EXPECT_EQ(always.max_joint_excess, near_only.max_joint_excess);
  EXPECT_EQ(always.max_dock_gap, near_only.max_dock_gap);
}

// a module that starts out of reach (0.8 m from the wall) and drives into it is stopped by it, on the very path
// it takes when the wall is collided in every step
TEST(WallReach, AModuleThatComesWithinReachStillMeetsTheWall) {
  const double arena = 2, start = 0.8;
  const Drive always = drive_at_the_wall(true, arena, start), near_only = drive_at_the_wall(false, arena, start);
  EXPECT_GT(always.r_max, arena - 0.1) << "the module reaches the wall";
  EXPECT_LT(near_only.r_max, arena) << "and does not pass it";
  EXPECT_EQ(always.r_max, near_only.r_max);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(always.end.pos[k], near_only.end.pos[k]) << k;
  for (int k = 0; k < 4; ++k) EXPECT_EQ(always.end.q[k], near_only.end.q[k]) << k;
}
