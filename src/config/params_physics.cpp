// Keys of the module, world, wandering, docking and assembly sections.
#include <limits>

#include "config/param_registry.hpp"

namespace modloco::detail {

void register_physics_params(ParamRegistry& r) {
  using S = Scenario;
  constexpr double big = 1e9;
  r.add("module.long_length", &S::module, &ModuleParams::long_length, 1e-3, 1, "m", "long part length");
  r.add("module.short_length", &S::module, &ModuleParams::short_length, 1e-3, 1, "m", "short part length");
  r.add("module.width", &S::module, &ModuleParams::width, 1e-3, 1, "m", "width of both parts");
  r.add("module.height", &S::module, &ModuleParams::height, 1e-3, 1, "m", "height of both parts");
  r.add("module.density", &S::module, &ModuleParams::density, 1, 1e5, "kg/m^3", "density of both parts");
  r.add("module.joint_limit", &S::module, &ModuleParams::joint_limit, 0, 1.5707963267948966, "rad",
        "joint stops, both axes, +-");
  r.add("module.joint_stop_bounce", &S::module, &ModuleParams::joint_stop_bounce, 0, 1, "",
        "restitution at the joint stops");
  r.add("module.kp", &S::module, &ModuleParams::kp, 0, 1e4, "1/s", "motor gain, velocity = kp (target - angle)");
  r.add("module.motor_fmax", &S::module, &ModuleParams::motor_fmax, 0, 1e4, "N m", "motor torque limit");
  r.add("module.wheel_radius", &S::module, &ModuleParams::wheel_radius, 1e-3, 1, "m", "stick-wheel radius");
  r.add("module.wheel_width", &S::module, &ModuleParams::wheel_width, 1e-4, 1, "m", "stick-wheel thickness");
  r.add("module.wheel_mass", &S::module, &ModuleParams::wheel_mass, 1e-6, 10, "kg", "mass of each wheel");
  r.add("module.wheel_axle_x", &S::module, &ModuleParams::wheel_axle_x, -1, 1, "m",
        "axle position from the long part's centre, + towards the short part");
  r.add("module.wheel_gap", &S::module, &ModuleParams::wheel_gap, 0, 0.1, "m", "wheel to long part clearance");
  r.add("module.wheel_fmax", &S::module, &ModuleParams::wheel_fmax, 0, 1e3, "N m", "wheel motor torque limit");
  // added 2026-12 (issue 22): quiet, as the dock keys below
  r.add("module.brake", &S::module, &ModuleParams::brake, 0, 0, "",
        "how a module with both wheels commanded to 0 holds: \"motor\" (wheel velocity 0; on quickstep 3.1 mm "
        "and 0.054 rad in 60 s) or \"servo\" (wheels and ground contacts run back to where the brake began; "
        "1.3 um); docs/model.md");
  r.quiet_at_default();
  r.add("module.brake_erp", &S::module, &ModuleParams::brake_erp, 0, 1, "",
        "module.brake \"servo\": share of the error corrected per step");
  r.quiet_at_default();

  r.add("world.gravity", &S::world, &WorldParams::gravity, 0, 1000, "m/s^2", "gravity along -z");
  r.add("world.step", &S::world, &WorldParams::step, 1e-5, 0.05, "s", "physics time step");
  r.add("world.solver", &S::world, &WorldParams::solver, 0, 0, "", "\"quickstep\" or \"step\" (exact LCP)");
  r.add("world.iterations", &S::world, &WorldParams::iterations, 1, 1000, "", "quickstep iterations per step");
  r.add("world.step_fallback", &S::world, &WorldParams::step_fallback, 0, 0, "",
        "when the exact solver (\"step\") fails in a step: \"quickstep\" redoes that step with quickstep, "
        "\"none\" keeps it");
  r.add("world.erp", &S::world, &WorldParams::erp, 0, 1, "", "global error reduction parameter");
  r.add("world.cfm", &S::world, &WorldParams::cfm, 0, 1, "", "global constraint force mixing");
  r.add("world.arena_radius", &S::world, &WorldParams::arena_radius, 0.05, 100, "m", "arena inner radius");
  r.add("world.wall_height", &S::world, &WorldParams::wall_height, 0.005, 10, "m", "arena wall height");
  r.add("world.wall_segments", &S::world, &WorldParams::wall_segments, 8, 4096, "", "boxes in the wall");
  r.add("world.mu_wheel", &S::world, &WorldParams::mu_wheel, 0, 100, "", "wheel friction coefficient");
  r.add("world.mu_body", &S::world, &WorldParams::mu_body, 0, 100, "", "box friction coefficient");
  r.add("world.contact_erp", &S::world, &WorldParams::contact_erp, 0, 1, "", "contact ERP");
  r.add("world.contact_cfm", &S::world, &WorldParams::contact_cfm, 0, 1, "", "contact CFM");
  r.add("world.max_contacts", &S::world, &WorldParams::max_contacts, 1, 64, "", "contact points per geom pair");
  r.add("world.explode_speed", &S::world, &WorldParams::explode_speed, 1e-3, big, "m/s",
        "speed that flags a run exploded");
  r.add("world.explode_spin", &S::world, &WorldParams::explode_spin, 1e-3, big, "rad/s",
        "spin that flags a run exploded");
  r.add("world.max_start_depth", &S::world, &WorldParams::max_start_depth, 0, 1, "m",
        "deepest overlap of bodies allowed when a world is loaded; deeper is refused");
  r.add("world.canonical_interval", &S::world, &WorldParams::canonical_interval, 0, big, "s",
        "interval at which the state is settled so that a world saved then continues bit for bit; 0 never");
  r.add("world.model", &S::world, &WorldParams::model, 0, 0, "",
        "\"reference\" or \"fast\" (wheels as driven contacts, fast_* settings; docs/model.md)");
  r.add("world.fast_step", &S::world, &WorldParams::fast_step, 1e-5, 0.05, "s",
        "physics step of the fast model while wandering (world.solver quickstep)");
  r.add("world.fast_solver", &S::world, &WorldParams::fast_solver, 0, 0, "",
        "fast model's solver while world.solver is quickstep: \"step\" (exact, at world.fast_step) or "
        "\"quickstep\" (world.fast_iterations)");
  r.add("world.fast_iterations", &S::world, &WorldParams::fast_iterations, 1, 1000, "",
        "quickstep iterations of the fast model (world.fast_solver quickstep)");
  r.add("world.fast_max_contacts", &S::world, &WorldParams::fast_max_contacts, 1, 64, "",
        "contact points per geom pair in the fast model");
  r.add("world.fast_wheels", &S::world, &WorldParams::fast_wheels, 0, 0, "",
        "fast model's wheels: \"driven\" (spheres, driven contacts), \"cylinders\" (driven cylinders) or "
        "\"bodies\" (the reference's wheel bodies)");
  r.add("world.fast_box_contacts_scaled", &S::world, &WorldParams::fast_box_contacts_scaled, 0, 1, "",
        "fast model: module-module contacts keep the reference's spring and damper at the fast step");
  r.add("world.engine", &S::world, &WorldParams::engine, 0, 0, "",
        "\"ode\", or \"mujoco\" (MuJoCo 2.2) for a group's locomotion only: optimise, evaluate, learn "
        "(docs/mujoco.md)");
  r.quiet_at_default();  // added 2026-12-17: the dumps and hashes of ODE runs are those of before
  r.add("world.mujoco_cone", &S::world, &WorldParams::mujoco_cone, 0, 0, "",
        "MuJoCo's friction cone: \"elliptic\" (mu in every direction) or \"pyramidal\" (faster, friction further "
        "from ODE's; docs/mujoco.md)");
  r.quiet_at_default();  // added 2026-12-22
  r.add("world.ground_spring", &S::world, &WorldParams::ground_spring, 0, 1e12, "N/m",
        "ground contacts as this spring per contact point, with world.ground_damper (0: contact_erp/cfm; ODE only)");
  r.quiet_at_default();  // added 2026-12-24
  r.add("world.ground_damper", &S::world, &WorldParams::ground_damper, 0, 1e9, "N s/m",
        "damper per ground contact point with world.ground_spring");
  r.quiet_at_default();

  r.add("wander.avg_speed", &S::wander, &WanderParams::avg_speed, 0, 10, "m/s", "starting rim speed of both wheels");
  r.add("wander.period", &S::wander, &WanderParams::period, 1e-3, 1e4, "s", "time between speed changes");
  r.add("wander.increment", &S::wander, &WanderParams::increment, 0, 10, "m/s",
        "rim speed moved from one wheel to the other each period");
  r.add("wander.max_difference", &S::wander, &WanderParams::max_difference, 0, 10, "m/s",
        "bound on the wheels' speed difference");
  r.add("wander.reverse_every", &S::wander, &WanderParams::reverse_every, 1, 1000000, "periods",
        "periods between possible reversals");
  r.add("wander.reverse_probability", &S::wander, &WanderParams::reverse_probability, 0, 1, "",
        "probability of a reversal");

  r.add("dock.enabled", &S::dock, &DockParams::enabled, 0, 1, "", "test collisions for docking");
  r.add("dock.d_max_cm", &S::dock, &DockParams::d_max_cm, -10, 100, "cm", "largest normal offset d");
  r.add("dock.l_max_cm", &S::dock, &DockParams::l_max_cm, 0, 100, "cm", "largest lateral offset l");
  r.add("dock.delta_max_deg", &S::dock, &DockParams::delta_max_deg, 0, 180, "deg",
        "largest |delta - pi| between the normals");
  r.add("dock.stop", &S::dock, &DockParams::stop, 0, 0.5, "rad", "dock joint stops, +-");
  r.add("dock.fmax", &S::dock, &DockParams::fmax, 0, 1e5, "N m", "dock joint holding torque");
  r.add("dock.switch_time", &S::dock, &DockParams::switch_time, 0, 1e4, "s", "time in mode 1 after docking");
  // added 2026-12 (issue 22): quiet, so that every run at the defaults keeps its dump, hash and bytes
  r.add("dock.hold", &S::dock, &DockParams::hold, 0, 0, "",
        "how a dock's motor holds: \"motor\" (velocity 0, the seed's; on quickstep 7 mN m bend it to its "
        "stops in 0.5 s) or \"servo\" (velocity = -dock.hold_erp * angle / step; 1e-4 rad); docs/model.md");
  r.quiet_at_default();
  r.add("dock.hold_erp", &S::dock, &DockParams::hold_erp, 0, 1, "",
        "dock.hold \"servo\": share of the angle corrected per step");
  r.quiet_at_default();
  r.add("dock.face_rule", &S::dock, &DockParams::face_rule, 0, 0, "",
        "face a contact is credited to: \"point\" (the side nearest the mean contact point; at a box's edge "
        "the last bits decide) or \"normal\" (the side whose normal is closest to the contact normal)");
  r.quiet_at_default();

  r.add("assembly.modules", &S::assembly, &AssemblyParams::modules, 1, 1000, "", "number of modules");
  r.add("assembly.time", &S::assembly, &AssemblyParams::time, 0, 1e7, "s", "simulated duration");
  r.add("assembly.seed", &S::assembly, &AssemblyParams::seed, 0, static_cast<double>(kMaxSeed), "", "experiment seed");
  r.add("assembly.sample_interval", &S::assembly, &AssemblyParams::sample_interval, 1e-3, 1e6, "s",
        "metrics sampling interval");
  r.add("assembly.min_spacing", &S::assembly, &AssemblyParams::min_spacing, 0, 10, "m",
        "smallest distance between module centres at placement");
  r.add("assembly.legs", &S::assembly, &AssemblyParams::legs, 0, 1, "", "build the stick-wheels");
}

}  // namespace modloco::detail
