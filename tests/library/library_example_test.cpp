// The worked example of docs/library.md, built and run: a user-written controller that reads the observations and
// drives a 3-module chain, and a user-written scene stepped in a loop. Only public headers are used.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "modloco/controller.hpp"
#include "modloco/world.hpp"

namespace {

using namespace modloco;

// a travelling wave along a chain: each module's yaw follows a sine delayed by a quarter period per module; a
// module with two docked neighbours (the middle of the chain) swings twice as far as an end. It also records what
// it saw.
class Wave : public Controller {
 public:
  static double target(int module, bool middle, double t) {
    return (middle ? 0.4 : 0.2) * std::sin(2 * kPi * (t - 0.25 * module));
  }
  void act(const Observation& obs, Controls& out) override {
    ++calls;
    order.push_back(obs.module());
    const bool middle = obs.neighbour(Face::long_rear) >= 0 && obs.neighbour(Face::short_front) >= 0;
    out.target = {target(obs.module(), middle, obs.time()), 0};
    out.passive = false;
    last_gravity = obs.gravity();
    peak_torque = std::max(peak_torque, std::abs(obs.motor_torque(0)));
    // contacts are the last collision pass's: a resting box is found touching in some passes, not all
    ground_calls += obs.touches_ground(Part::long_part);
    module_calls += obs.touches_module(Part::long_part) || obs.touches_module(Part::short_part);
  }
  int calls = 0;
  std::vector<int> order;
  Vec3 last_gravity{0, 0, 0};
  double peak_torque = 0;
  int ground_calls = 0;
  int module_calls = 0;
};

// three modules without wheels docked short_front to long_rear, all under external control
std::unique_ptr<World> chain(const Scenario& s) {
  auto w = std::make_unique<World>(s);
  for (int i = 0; i < 3; ++i) w->add_module(0.07 * i, 0, 0, false, Mode::external);
  w->attach(0, Face::short_front, 1, Face::long_rear);
  w->attach(1, Face::short_front, 2, Face::long_rear);
  return w;
}

TEST(LibraryExample, AUserControllerDrivesAThreeModuleChainFromItsObservations) {
  Scenario s;
  s.dock.enabled = false;
  auto w = chain(s);
  auto wave = std::make_shared<Wave>();
  for (int m = 0; m < 3; ++m) w->set_controller(m, wave);
  // before any step the sensors already answer: upright modules, docked neighbours per face
  const Observation first(*w, 1);
  EXPECT_NEAR(first.gravity()[2], -1, 1e-9);
  EXPECT_EQ(first.neighbour(Face::long_rear), 0);
  EXPECT_EQ(first.neighbour(Face::short_front), 2);
  EXPECT_EQ(Observation(*w, 0).neighbour(Face::long_rear), -1);
  const int steps = 2000;
  for (int i = 0; i < steps; ++i) w->step();
  ASSERT_FALSE(w->exploded()) << w->explosion();
  EXPECT_EQ(wave->calls, 3 * steps);
  EXPECT_EQ(std::vector<int>(wave->order.begin(), wave->order.begin() + 6), (std::vector<int>{0, 1, 2, 0, 1, 2}));
  EXPECT_GT(wave->ground_calls, 0);
  EXPECT_EQ(wave->module_calls, 0);  // docked neighbours are not collided, and the ends never meet
  EXPECT_GT(wave->peak_torque, 0);  // the motors worked against the chain's inertia and friction
  EXPECT_NEAR(wave->last_gravity[2], -1, 0.1);
  // the servos follow the wave: module 1's yaw is near its last target (a 1 Hz sine, kp = 40/s: lags ~ 0.06 rad)
  const double last = Wave::target(1, true, w->time() - w->model().step);
  EXPECT_NEAR(w->joint_angle(1, 0), last, 0.1);
  // the commands a controller writes are the module's commands in force, saved in its state
  EXPECT_FALSE(w->state().modules[1].passive);
  EXPECT_EQ(w->state().modules[1].target[0], last);
}

TEST(LibraryExample, AControllerSeesNothingWhilePassiveAndRunsTheSameTwice) {
  Scenario s;
  s.dock.enabled = false;
  auto run = [&](bool drive) {
    auto w = chain(s);
    auto wave = std::make_shared<Wave>();
    if (drive)
      for (int m = 0; m < 3; ++m) w->set_controller(m, wave);
    for (int i = 0; i < 500; ++i) w->step();
    return std::pair{w->state(), wave->calls};
  };
  const auto [a, calls_a] = run(true);
  const auto [b, calls_b] = run(true);
  const auto [c, calls_c] = run(false);
  EXPECT_EQ(calls_a, 1500);
  EXPECT_EQ(calls_c, 0);
  for (int m = 0; m < 3; ++m) {
    EXPECT_EQ(a.modules[m].bodies[0].pose.pos, b.modules[m].bodies[0].pose.pos);  // bit for bit
    EXPECT_NE(a.modules[m].joint_angle[0], c.modules[m].joint_angle[0]);
  }
}

// a scene written by hand, stepped in the user's own loop: four wandering modules in the arena
TEST(LibraryExample, AUserSceneSteppedInALoop) {
  Scenario s;
  World w(s);
  const double r = 0.2;
  for (int i = 0; i < 4; ++i) {
    const double a = kPi / 2 * i;
    w.add_module(r * std::cos(a), r * std::sin(a), a + kPi / 2, true, Mode::wander, 100 + i);
  }
  std::vector<Vec3> start;
  for (int m = 0; m < 4; ++m) start.push_back(w.body(m, Part::long_part).pose.pos);
  double travelled = 0;
  while (w.time() < 2.0 && !w.exploded()) {
    w.step();
    if (w.steps() % 100 == 0)
      for (int m = 0; m < 4; ++m) {
        const Observation o(w, m);
        EXPECT_TRUE(o.touches_ground(Part::wheel_left) || o.touches_ground(Part::wheel_right)) << m;
        EXPECT_EQ(o.mode(), Mode::wander);
      }
  }
  ASSERT_FALSE(w.exploded()) << w.explosion();
  EXPECT_EQ(w.steps(), 2000u);
  for (int m = 0; m < 4; ++m) travelled += norm(w.body(m, Part::long_part).pose.pos - start[m]);
  EXPECT_GT(travelled / 4, 0.05);  // wandering at 5 cm/s for 2 s
  EXPECT_NE(Observation(w, 0).wheel_speed(0), 0);
}

}  // namespace
