// Holding still on quickstep (issue 22, items 1, 2 and 4): a loaded dock (dock.hold), a braked module
// (module.brake) and the face a contact at a box's edge is credited to (dock.face_rule). Each new rule is a key
// whose default keeps the old behaviour; the tests show the old behaviour's fault and the new rule's fix.
#include <gtest/gtest.h>

#include <cmath>

#include "modloco/world.hpp"

using namespace modloco;

namespace {

Scenario quiet() {
  Scenario s;
  s.wander.increment = 0;
  s.wander.reverse_probability = 0;
  return s;
}

double rotation_angle(const Quat& q) {
  const double s = std::sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  return 2 * std::atan2(s, std::abs(q[0]));
}

// bench/hold_probe.cpp's dock scene: module 0 pinned, module 1 docked long_rear to long_rear and carried by the
// dock alone under gravity along (0, 1, 1)/sqrt 2 (about 7 mN m on the dock); its deflection after `time` (rad)
double dock_deflection(const Scenario& s, double time) {
  World w(s);
  w.add_module(0, 0, 0, false, Mode::external);
  w.add_module(-0.1, 0, 0, false, Mode::external);
  w.attach(0, Face::long_rear, 1, Face::long_rear);
  w.pin(0);
  for (int m = 0; m < 2; ++m) w.set_passive(m, false);
  const double c = 9.81 / std::sqrt(2.0);
  w.set_gravity({0, c, c});
  const Quat rel0 = w.docks().at(0).rel.q;
  w.advance_to(time);
  EXPECT_FALSE(w.exploded()) << w.explosion();
  const Quat qa = w.body(0, Part::long_part).pose.q, qb = w.body(1, Part::long_part).pose.q;
  return rotation_angle(qmul(qmul(qconj(qa), qb), qconj(rel0)));
}

}  // namespace

// the seed's holding motor (velocity 0) on quickstep lets a few mN m bend the dock to its 0.01 rad stop within
// seconds; the servo holds it near zero
TEST(Hold, DockServoHoldsALoadedDockOnQuickstep) {
  Scenario s = quiet();
  ASSERT_EQ(s.world.solver, "quickstep");
  const double motor = dock_deflection(s, 3.0);
  s.dock.hold = "servo";
  const double servo = dock_deflection(s, 3.0);
  RecordProperty("motor_rad", std::to_string(motor));
  RecordProperty("servo_rad", std::to_string(servo));
  EXPECT_GT(motor, 0.5 * s.dock.stop) << "the old motor held: the fault this key fixes is gone";
  EXPECT_LT(servo, 1e-3);
}

namespace {

// Two legless modules nose to nose along x, module 1 raised by `raise` and pitched by `pitch` (rad, about y through
// its short part's front-bottom edge) so that only that edge of its short part touches module 0's short_front face,
// `gap` (m, negative: overlap) from it. Returns the world after its first step, in which the contact is tested.
std::unique_ptr<World> edge_scene(const Scenario& s, double raise, double pitch, double gap) {
  World base(s);
  base.add_module(0, 0, 0, false, Mode::external);
  base.add_module(0.08, 0, kPi, false, Mode::external);  // short_front faces touch at x = 0.04
  WorldState st = base.state();
  // the edge of module 1's short part nearest module 0: x = 0.04, z = 0 (its bottom)
  const Vec3 pivot{0.04, 0, 0};
  const Quat q = qaxis({0, 1, 0}, pitch);
  const Vec3 shift = Vec3{gap, 0, raise} + pivot - rotate(q, pivot);
  for (int p = 0; p < 2; ++p) {
    Pose& pose = st.modules[1].bodies[p].pose;
    pose = {shift + rotate(q, pose.pos), qmul(q, pose.q)};
  }
  auto w = std::make_unique<World>(s, st);
  w->step();
  return w;
}

}  // namespace

// A contact along one box's edge: every contact point lies on the edge between module 1's short_front and its
// short_bottom (its short part pitched 0.06 rad, the edge touching module 0's short_front 2 mm above module 0's
// bottom), and the side nearest the mean point is decided by the last bits of the pose: with the overlap changed by
// tens of micrometres the point rule credits module 1's contact now to short_front (docked), now to short_bottom
// (refused by d, measured between short_front and short_bottom). The faces pass all three tests (d and l within
// tolerance, the normals 3.4 degrees from opposed), and under "normal" the two short_fronts dock every time.
TEST(Hold, FaceByNormalDocksEdgeContactsThePointRuleCreditsToTheNextSide) {
  int point_docked = 0, point_refused_d = 0;
  for (double gap : {-5e-5, -1e-4, -2e-4, -4e-4}) {
    SCOPED_TRACE(gap);
    Scenario s = quiet();
    auto point = edge_scene(s, 0.002, 0.06, gap);
    point_docked += static_cast<int>(point->docks().size());
    point_refused_d += static_cast<int>(point->docking_stats().refused_d);
    s.dock.face_rule = "normal";
    auto normal = edge_scene(s, 0.002, 0.06, gap);
    const DockingStats& st = normal->docking_stats();
    ASSERT_EQ(normal->docks().size(), 1u) << "refused_face " << st.refused_face << ", d " << st.refused_d << ", l "
                                          << st.refused_l << ", delta " << st.refused_delta;
    EXPECT_EQ(normal->docks()[0].a.face, Face::short_front);
    EXPECT_EQ(normal->docks()[0].b.face, Face::short_front);
  }
  RecordProperty("point_rule_docked_of_4", std::to_string(point_docked));
  EXPECT_LT(point_docked, 4) << "the point rule docked every pose: these poses no longer show the fault";
  EXPECT_GT(point_refused_d, 0);
}

namespace {

// one module braked on its wheels (mode 2, both wheels commanded to 0) after a 1 s settle: how far its long part
// moves (m) and how far its heading turns (rad) in the next `time` seconds
std::pair<double, double> brake_creep(const Scenario& s, double time) {
  World w(s);
  w.add_module(0, 0, 0.3, true, Mode::external);
  for (int k = 0; k < 2; ++k) w.set_wheel_speed(0, k, 0);
  w.advance_to(1.0);
  const Pose a = w.body(0, Part::long_part).pose;
  w.advance_to(1.0 + time);
  const Pose b = w.body(0, Part::long_part).pose;
  EXPECT_FALSE(w.exploded()) << w.explosion();
  const Vec3 ha = rotate(a.q, {1, 0, 0}), hb = rotate(b.q, {1, 0, 0});
  const Vec3 d = b.pos - a.pos;
  return {std::hypot(d[0], d[1]), std::abs(std::remainder(std::atan2(hb[1], hb[0]) - std::atan2(ha[1], ha[0]), 2 * kPi))};
}

}  // namespace

// a braked module on quickstep slides and turns (the wheel motors and the friction rows are velocity constraints
// whose errors add up); the brake servo anchors it
TEST(Hold, BrakeServoKeepsABrakedModuleInPlaceOnQuickstep) {
  Scenario s = quiet();
  const auto [moved, turned] = brake_creep(s, 20.0);
  s.module.brake = "servo";
  const auto [moved_servo, turned_servo] = brake_creep(s, 20.0);
  RecordProperty("motor_mm", std::to_string(moved * 1000));
  RecordProperty("servo_mm", std::to_string(moved_servo * 1000));
  EXPECT_GT(moved, 3e-4) << "the old brake held: the fault this key fixes is gone";
  EXPECT_GT(turned, 5e-3);
  EXPECT_LT(moved_servo, 5e-5);
  EXPECT_LT(turned_servo, 1e-3);
}
