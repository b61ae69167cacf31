// Keys of the locomotion section: group evaluation and the honesty checks.
#include "config/param_registry.hpp"

namespace modloco::detail {

void register_locomotion_params(ParamRegistry& r) {
  using S = Scenario;
  using L = LocomotionParams;
  r.add("locomotion.frequency", &S::locomotion, &L::frequency, 0.01, 100, "Hz", "oscillator frequency");
  r.add("locomotion.solver", &S::locomotion, &L::solver, 0, 0, "", "\"step\" or \"quickstep\" while a group moves");
  r.add("locomotion.arena_radius", &S::locomotion, &L::arena_radius, 0.5, 1e4, "m", "distance to the wall");
  r.add("locomotion.settle", &S::locomotion, &L::settle, 0, 100, "s", "joints hold still before the gait");
  r.add("locomotion.transition", &S::locomotion, &L::transition, 0, 100, "s",
        "targets blend from holding to the oscillators");
  r.add("locomotion.eval_time", &S::locomotion, &L::eval_time, 0.01, 1e5, "s", "distance measured over this time");
  r.add("locomotion.pretest_cycles", &S::locomotion, &L::pretest_cycles, 0, 1000, "", "network pre-test length");
  r.add("locomotion.saturation_margin", &S::locomotion, &L::saturation_margin, 0, 10, "rad",
        "pre-test output beyond joint limit + this saturates");
  r.add("locomotion.angle_margin", &S::locomotion, &L::angle_margin, 0, 1.5, "rad",
        "decoded oscillators keep this far inside the joint limit");
  r.add("locomotion.init_offset", &S::locomotion, &L::init_offset, 0, 1, "",
        "network start x = x~ + this sqrt(E)");
  r.add("locomotion.allow_artifacts", &S::locomotion, &L::allow_artifacts, 0, 1, "",
        "score artifact gaits as the seed did");
  r.add("locomotion.max_rise", &S::locomotion, &L::max_rise, 0, 10, "m", "largest rise of the centre of mass");
  r.add("locomotion.max_vertical_speed", &S::locomotion, &L::max_vertical_speed, 0, 100, "m/s",
        "largest vertical speed of the centre of mass");
  r.add("locomotion.max_airborne", &S::locomotion, &L::max_airborne, 0, 100, "s",
        "longest time with no box on the ground");
  r.add("locomotion.max_depth", &S::locomotion, &L::max_depth, 0, 1, "m", "deepest contact penetration");
  r.add("locomotion.max_joint_excess", &S::locomotion, &L::max_joint_excess, 0, 10, "rad",
        "largest excursion past a joint limit");
  r.add("locomotion.max_dock_gap", &S::locomotion, &L::max_dock_gap, 0, 1, "m", "largest shift of a docked part from its docked pose");
  r.add("locomotion.half_step_tolerance", &S::locomotion, &L::half_step_tolerance, 0, 10, "",
        "allowed relative change of the distance at each finer step");
  r.add("locomotion.half_step_min", &S::locomotion, &L::half_step_min, 0, 1e4, "m",
        "distance above which the finer-step re-runs are done");
  r.add("locomotion.step_checks", &S::locomotion, &L::step_checks, 0, 4, "",
        "re-runs at the step halved 1..this many times");
  r.add("locomotion.phase_genome", &S::locomotion, &L::phase_genome, 0, 0, "",
        "phase encoding's genome: \"seed\", \"per_oscillator\" or \"tree\"");
  r.quiet_at_default();
  r.add("locomotion.step_check_policy", &S::locomotion, &L::step_check_policy, 0, 0, "",
        "optimisers re-run at finer steps \"every\" gait or only one that beats the \"best\" so far");
  r.quiet_at_default();
  r.add("locomotion.stop_on_reject", &S::locomotion, &L::stop_on_reject, 0, 1, "",
        "end an evaluation at the first step an honesty check has fired");
  r.quiet_at_default();
  r.add("locomotion.finer_springs", &S::locomotion, &L::finer_springs, 0, 0, "",
        "finer-step re-runs keep ERP/CFM (\"stiffer\" contacts) or the full step's springs and dampers (\"same\")");
  r.quiet_at_default();
}

}  // namespace modloco::detail
