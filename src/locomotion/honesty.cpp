// The per-step honesty measures and their verdict, moved out of gait.cpp unchanged so that learning can call them.
#include "locomotion/honesty.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace modloco::detail {

namespace {
Vec3 com_velocity(const World& w) {
  Vec3 p{0, 0, 0};
  double mass = 0;
  for (int m = 0; m < w.module_count(); ++m)
    for (Part part : {Part::long_part, Part::short_part}) {
      const double pm = w.scenario().module.density * 8 * half_extents(w.scenario().module, part)[0] *
                        half_extents(w.scenario().module, part)[1] * half_extents(w.scenario().module, part)[2];
      p = p + pm * w.body(m, part).linvel;
      mass += pm;
    }
  return (1 / mass) * p;
}
}  // namespace

Scenario moving_scenario(const Scenario& base) {
  Scenario s = base;
  s.world.solver = base.locomotion.solver;
  s.world.arena_radius = base.locomotion.arena_radius;
  s.dock.enabled = false;
  return s;
}

void HonestyMeter::observe(const World& w, Evaluation& ev) {
  const Scenario& s = w.scenario();
  const double dt = s.world.step;
  const double limit = s.module.joint_limit;
  const Vec3 c = w.centre_of_mass();
  ev.max_rise = std::max(ev.max_rise, c[2] - z0);
  ev.max_vertical_speed = std::max(ev.max_vertical_speed, std::abs(com_velocity(w)[2]));
  airborne = w.contact_stats().ground_box_pairs == 0 ? airborne + dt : 0;
  ev.max_airborne = std::max(ev.max_airborne, airborne);
  ev.max_depth = std::max(ev.max_depth, w.contact_stats().max_depth);
  for (int m = 0; m < w.module_count(); ++m)
    for (int a = 0; a < 2; ++a)
      ev.max_joint_excess = std::max(ev.max_joint_excess, std::abs(w.joint_angle(m, a)) - limit);
  for (const Dock& d : w.docks()) {
    // where b's part is in a's part frame, against where it was when the dock formed
    const Pose pa = w.body(d.a.module, face_geometry(s.module, d.a.face).part).pose;
    const Pose pb = w.body(d.b.module, face_geometry(s.module, d.b.face).part).pose;
    ev.max_dock_gap = std::max(ev.max_dock_gap, norm(relative(pa, pb).pos - d.rel.pos));
  }
  ev.solver_messages += w.contact_stats().solver_messages;
}

std::string honesty_verdict(const Evaluation& ev, const LocomotionParams& L) {
  char buf[400];
  if (ev.max_rise > L.max_rise) {
    std::snprintf(buf, sizeof buf, "airborne: centre of mass rose %.3f m (locomotion.max_rise %.3f)", ev.max_rise,
                  L.max_rise);
  } else if (ev.max_vertical_speed > L.max_vertical_speed) {
    std::snprintf(buf, sizeof buf, "bouncing: vertical speed %.3f m/s (locomotion.max_vertical_speed %.3f)",
                  ev.max_vertical_speed, L.max_vertical_speed);
  } else if (ev.max_airborne > L.max_airborne) {
    std::snprintf(buf, sizeof buf, "airborne: no box on the ground for %.3f s (locomotion.max_airborne %.3f)",
                  ev.max_airborne, L.max_airborne);
  } else if (ev.max_depth > L.max_depth) {
    std::snprintf(buf, sizeof buf, "penetration: contact %.4f m deep (locomotion.max_depth %.4f)", ev.max_depth,
                  L.max_depth);
  } else if (ev.max_joint_excess > L.max_joint_excess) {
    std::snprintf(buf, sizeof buf, "joint limit: passed by %.3f rad (locomotion.max_joint_excess %.3f)",
                  ev.max_joint_excess, L.max_joint_excess);
  } else if (ev.max_dock_gap > L.max_dock_gap) {
    std::snprintf(buf, sizeof buf, "dock torn: faces %.4f m apart (locomotion.max_dock_gap %.4f)", ev.max_dock_gap,
                  L.max_dock_gap);
  } else if (ev.solver_messages > 0) {
    std::snprintf(buf, sizeof buf, "solver trouble: ODE raised %d solver messages", ev.solver_messages);
  } else {
    return {};
  }
  return buf;
}

}  // namespace modloco::detail
