// A dropped group on either engine, step by step (docs/mujoco.md, "Validation"): the probe that found why MuJoCo
// launched chain4 after an impact. Prints the centre of mass height, the fastest body, the fastest joint and dock
// rates and the ground contacts every few steps; a probe, not a test.
//
//   modloco_mujoco_drop_probe [ENGINE=mujoco] [HEIGHT=0.03] [DURATION=1] [EVERY=5] [GROUP=chain4]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "engine/engine.hpp"
#include "modloco/config.hpp"
#include "modloco/optim/gait_problem.hpp"
#include "modloco/world.hpp"

using namespace modloco;

int main(int argc, char** argv) {
  const std::string engine = argc > 1 ? argv[1] : "mujoco";
  const double height = argc > 2 ? std::atof(argv[2]) : 0.03;
  const double duration = argc > 3 ? std::atof(argv[3]) : 1.0;
  const int every = argc > 4 ? std::atoi(argv[4]) : 5;
  const std::string group = argc > 5 ? argv[5] : "chain4";
  Scenario s;
  s.world.solver = s.locomotion.solver;
  s.world.arena_radius = s.locomotion.arena_radius;
  s.dock.enabled = false;
  s.world.engine = engine;
  WorldState g = optim::load_gait_group(std::string(MODLOCO_SOURCE_DIR) + "/data/groups/" + group + ".json", Scenario{});
  for (ModuleState& m : g.modules)
    for (BodyState& b : m.bodies) b.pose.pos[2] += height;
  World w(s, g);
  for (int m = 0; m < w.module_count(); ++m)
    for (int a = 0; a < 2; ++a) w.set_joint_target(m, a, g.modules[m].target[a]);
  std::printf("# t com_z top_v top_w joint_err ground_pairs\n");
  double tmax = 0, zmax = 0, touch = -1, low = 1e9, bounce = 0;
  while (w.time() < duration - 1e-9) {
    w.step();
    double v = 0, om = 0, err = 0;
    for (int m = 0; m < w.module_count(); ++m) {
      for (Part p : {Part::long_part, Part::short_part}) {
        v = std::max(v, norm(w.body(m, p).linvel));
        om = std::max(om, norm(w.body(m, p).angvel));
      }
      for (int a = 0; a < 2; ++a) {
        err = std::max(err, std::abs(w.joint_angle(m, a) - g.modules[m].target[a]));
        tmax = std::max(tmax, std::abs(detail::engine_of(w).motor_torque(m, a)));
      }
    }
    const double z = w.centre_of_mass()[2];
    zmax = std::max(zmax, w.time() > 0.1 ? z : 0.0);
    if (touch < 0 && w.contact_stats().ground_box_pairs > 0) touch = w.time();
    if (touch >= 0) {
      low = std::min(low, z);
      bounce = std::max(bounce, z - low);
    }
    if (w.steps() % every == 0)
      std::printf("%.3f %.5f %.4f %.3f %.5f %d\n", w.time(), z, v, om, err, w.contact_stats().ground_box_pairs);
    if (w.exploded()) {
      std::printf("# exploded: %s\n", w.explosion().c_str());
      break;
    }
  }
  double v = 0;
  for (int m = 0; m < w.module_count(); ++m)
    for (Part p : {Part::long_part, Part::short_part}) v = std::max(v, norm(w.body(m, p).linvel));
  std::printf("# first contact %.3f s, bounce %.2f mm (the rise above the lowest point since), highest after 0.1 s "
              "%.2f mm, end %.3f mm, top speed at the end %.2g m/s, largest motor torque %.3g N m, solver messages %llu\n",
              touch, 1000 * bounce, 1000 * zmax, 1000 * w.centre_of_mass()[2], v, tmax,
              static_cast<unsigned long long>(w.solver_messages()));
}
