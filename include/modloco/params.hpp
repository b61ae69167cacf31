#pragma once
/// Parameters of a modloco scenario: every physical and algorithmic constant, with the seed's defaults.
/// SI units unless the member name carries another (`_cm`, `_deg`). The TOML keys are `<section>.<member>`;
/// docs/parameters.md lists them with their ranges (`modloco config --markdown` regenerates it).
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace modloco {

/// the largest seed of every command and seed key (assembly.seed, gaits.seed), below which the sweep also derives
/// its runs' seeds, so that one seed is valid everywhere; a double holds it exactly
inline constexpr std::uint64_t kMaxSeed = 9200000000000000000ULL;

/// one module (seed §2.2): two boxes joined by a 2-DOF universal joint, two stick-wheels on the long part
struct ModuleParams {
  double long_length = 0.04;        ///< long part length along the module axis (m); seed: 4 cm
  double short_length = 0.02;       ///< short part length (m); seed: 2 cm
  double width = 0.02;              ///< both parts' width (m); seed: 2 cm
  double height = 0.02;             ///< both parts' height (m); seed: 2 cm
  double density = 1000;            ///< body density (kg/m^3); seed: 1 g/cm^3, so 24 g a module
  double joint_limit = 1.5707963267948966;  ///< joint stops, both axes (rad); seed: +-pi/2
  double joint_stop_bounce = 0.1;   ///< restitution at the joint stops (0..1); seed: "small"
  double kp = 40;                   ///< motor gain: velocity = kp (target - angle) (1/s); seed: 40
  double motor_fmax = 5;            ///< motor torque limit (N m); seed: 5
  double wheel_radius = 0.012;      ///< stick-wheel radius (m); seed silent (docs/model.md)
  double wheel_width = 0.004;       ///< stick-wheel thickness along its axle (m); seed silent
  double wheel_mass = 0.001;        ///< each wheel's mass (kg), on top of the 24 g; seed silent
  double wheel_axle_x = -0.005;     ///< axle position along the long part from its centre, + towards the short part (m)
  double wheel_gap = 0.001;         ///< clearance between a wheel and the long part's side (m)
  double wheel_fmax = 0.05;         ///< wheel motor torque limit (N m); seed silent
  std::string brake = "motor";      ///< how a module whose wheels are both commanded to 0 holds (docs/model.md,
                                    ///< "Holding still"): "motor", wheel velocity 0 (on quickstep the module
                                    ///< creeps), or "servo": the wheels and the module's ground contacts run back
                                    ///< to where they were when the brake began
  double brake_erp = 0.5;           ///< module.brake "servo": share of the error corrected per step (1)
};

/// the world: ground, arena wall, integrator, contacts, explosion thresholds
struct WorldParams {
  double gravity = 9.81;            ///< gravity along -z (m/s^2)
  double step = 0.001;              ///< physics time step (s); seed: 1 ms
  std::string solver = "quickstep"; ///< "quickstep": ODE's iterative solver; "step": exact LCP (docs/model.md)
  int iterations = 20;              ///< quickstep iterations per step (solver = "quickstep" only)
  std::string step_fallback = "quickstep"; ///< when the exact solver ("step") reports a failure in a step, redo
                                    ///< that step from its start with quickstep ("quickstep"), or keep the
                                    ///< failed step ("none", as before 2026-12-14); docs/model.md
  double erp = 0.2;                 ///< global error reduction parameter (ODE default)
  double cfm = 1e-5;                ///< global constraint force mixing (ODE default for doubles)
  double arena_radius = 0.5;        ///< circular arena's inner radius (m); seed silent
  double wall_height = 0.05;        ///< wall height (m)
  int wall_segments = 72;           ///< boxes that make up the circular wall
  double mu_wheel = 1.0;            ///< Coulomb friction of a wheel on the ground or a module
  double mu_body = 0.3;             ///< Coulomb friction between boxes, and boxes on the ground or wall
  double contact_erp = 0.2;         ///< contact softness: ERP of contact joints
  double contact_cfm = 1e-5;        ///< contact softness: CFM of contact joints
  int max_contacts = 4;             ///< contact points kept per colliding pair of geoms
  double explode_speed = 20;        ///< any body faster than this flags the run exploded (m/s)
  double explode_spin = 2000;       ///< any body spinning faster than this flags the run exploded (rad/s)
  double max_start_depth = 0.002;   ///< a loaded world whose bodies overlap deeper than this is refused (m);
                                    ///< resting contacts are far shallower (docs/hardening.md)
  double canonical_interval = 1;    ///< every this many seconds the world settles its state bits so that a world
                                    ///< saved then continues bit for bit (s); 0: never (docs/world-format.md)
  std::string model = "reference";  ///< "reference": the physics of docs/model.md; "fast": the cheaper model of
                                    ///< docs/model.md "Fast model" (wheels as driven contacts, own broad phase,
                                    ///< and while wandering its own fast_solver and fast_step); docs/performance.md
  double fast_step = 0.02;          ///< physics step of the fast model while wandering (s; validated at 20 ms with
                                    ///< fast_solver "step"; the first fast model: 10 ms on quickstep); with
                                    ///< `solver` "step" the fast model keeps world.step
  std::string fast_solver = "step"; ///< the fast model's solver when `solver` is "quickstep" (the wandering
                                    ///< phase): "step", ODE's exact solver at fast_step (validated,
                                    ///< docs/performance.md), or "quickstep" at fast_step with fast_iterations
                                    ///< (the first fast model, which docks 4-9 % more than the reference).
                                    ///< With `solver` "step" the fast model keeps world.step (locomotion)
  int fast_iterations = 10;         ///< quickstep iterations of the fast model (fast_solver "quickstep")
  int fast_max_contacts = 4;        ///< contact points kept per colliding pair of geoms in the fast model
  std::string fast_wheels = "driven";  ///< fast model's wheels: "driven" (spheres on the long part whose ground
                                       ///< contacts carry the rim speed), "cylinders" (the same with the wheels'
                                       ///< cylinders) or "bodies" (the reference's wheel bodies on motor hinges),
                                       ///< for bisecting the fast model's bias (docs/performance.md)
  bool fast_box_contacts_scaled = false; ///< fast model: contacts between two modules' boxes get the ERP and CFM
                                         ///< that give, at the fast step, the spring and damper contact_erp and
                                         ///< contact_cfm give at `step` (docs/performance.md, "Why the fast model
                                         ///< docked more"); false (the default, the model the validation
                                         ///< ran): contact_erp and contact_cfm as they are
  std::string engine = "ode";       ///< physics engine: "ode", or "mujoco" (MuJoCo 2.2) for the locomotion of an
                                    ///< assembled group only (optimise, evaluate, learn); docs/mujoco.md
  std::string mujoco_cone = "elliptic";  ///< MuJoCo's friction cone: "elliptic" (mu in every direction, the
                                         ///< default) or "pyramidal" (faster; mu on the contact's axes, mu/sqrt2 on
                                         ///< the diagonals); ODE runs ignore it (docs/mujoco.md, "Throughput")
  /// the ground as a spring and damper per contact point, in physical units, instead of contact_erp/cfm: ODE's
  /// ERP and CFM are worked out from them at the model's step, so a finer step keeps the same ground (0: off, the
  /// ground's contacts take contact_erp and contact_cfm). ODE only; docs/locomotion.md, "A softer ground"
  double ground_spring = 0;  ///< N/m
  double ground_damper = 0;  ///< N s/m
};

/// the names of a choice as text, each in double quotes when `quoted`: "a", "b" or "c" (or a, b or c)
inline std::string choice_list(const std::vector<const char*>& allowed, bool quoted = true) {
  const std::string q = quoted ? "\"" : "";
  std::string list;
  for (std::size_t i = 0; i < allowed.size(); ++i)
    list += (i == 0 ? "" : i + 1 == allowed.size() ? " or " : ", ") + q + allowed[i] + q;
  return list;
}

/// the position of `value` among `allowed`, or -1
inline int choice_index(const std::vector<const char*>& allowed, std::string_view value) {
  for (std::size_t i = 0; i < allowed.size(); ++i)
    if (value == allowed[i]) return static_cast<int>(i);
  return -1;
}

/// The first of the world's named choices (solver, step_fallback, model, fast_solver, fast_wheels, engine,
/// mujoco_cone) that names nothing known, as (key, message); an empty key when all are known. One list for the
/// configuration's check and the World's.
inline std::pair<std::string, std::string> world_choice_problem(const WorldParams& w) {
  struct Choice {
    const char* key;
    const std::string* value;
    std::vector<const char*> allowed;
  };
  const Choice choices[] = {{"world.solver", &w.solver, {"quickstep", "step"}},
                            {"world.step_fallback", &w.step_fallback, {"quickstep", "none"}},
                            {"world.model", &w.model, {"reference", "fast"}},
                            {"world.fast_solver", &w.fast_solver, {"step", "quickstep"}},
                            {"world.fast_wheels", &w.fast_wheels, {"driven", "cylinders", "bodies"}},
                            {"world.engine", &w.engine, {"ode", "mujoco"}},
                            {"world.mujoco_cone", &w.mujoco_cone, {"elliptic", "pyramidal"}}};
  for (const Choice& c : choices)
    if (choice_index(c.allowed, *c.value) < 0) return {c.key, "'" + *c.value + "' is not " + choice_list(c.allowed)};
  return {};
}

/// how adaptive links set their weights (cpg.adapt_rule; cpg::AdaptParams::rule)
enum class AdaptRule {
  seed,   ///< gradient descent on the seed's state error of Eq 3.7, with momentum and epochs (Eq 3.8-3.11)
  phase,  ///< weights set from the measured phase error, of bounded size (docs/oscillators.md)
};

/// how the phase encoding lays out its target phase differences (locomotion.phase_genome, docs/locomotion.md)
enum class PhaseGenome {
  seed,            ///< one target per wired pair, drawn independently: around a loop they need not close (§4.1.2)
  per_oscillator,  ///< one phase theta_k per oscillator; every wired pair's target is theta_i - theta_j
  tree,            ///< one target per link of a spanning tree of the oscillators, and only those links adapt
};

/// the names of AdaptRule and PhaseGenome in the order of their values: the one list that the scenario's check
/// (validate), the parsers and to_string use
inline const std::vector<const char*>& adapt_rule_names() {
  static const std::vector<const char*> names = {"seed", "phase"};
  return names;
}
inline const std::vector<const char*>& phase_genome_names() {
  static const std::vector<const char*> names = {"seed", "per_oscillator", "tree"};
  return names;
}

/// "seed" or "phase"
inline const char* to_string(AdaptRule r) {
  return adapt_rule_names()[static_cast<std::size_t>(r)];
}
/// "seed", "per_oscillator" or "tree"
inline const char* to_string(PhaseGenome g) {
  return phase_genome_names()[static_cast<std::size_t>(g)];
}
/// parse "seed" or "phase"; throws std::invalid_argument otherwise
inline AdaptRule parse_adapt_rule(std::string_view s) {
  const int k = choice_index(adapt_rule_names(), s);
  if (k < 0)
    throw std::invalid_argument("adaptive rule must be " + choice_list(adapt_rule_names()) + ", not \"" +
                                std::string(s) + "\"");
  return static_cast<AdaptRule>(k);
}
/// parse "seed", "per_oscillator" or "tree"; throws std::invalid_argument otherwise
inline PhaseGenome parse_phase_genome(std::string_view s) {
  const int k = choice_index(phase_genome_names(), s);
  if (k < 0)
    throw std::invalid_argument("unknown phase genome '" + std::string(s) + "' (" +
                                choice_list(phase_genome_names(), false) + ")");
  return static_cast<PhaseGenome>(k);
}

/// Brownian wandering of free modules (seed §2.2.3)
struct WanderParams {
  double avg_speed = 0.05;          ///< starting speed of both wheels, as rim speed (m/s); seed silent
  double period = 0.5;              ///< time between two speed changes (s); seed silent
  double increment = 0.01;          ///< rim speed added to one wheel and taken from the other each period (m/s)
  double max_difference = 0.05;     ///< bound on |left - right| rim speed (m/s), keeps the walk from spinning
  int reverse_every = 3;            ///< every this many periods both speeds may be reversed; seed: 3
  double reverse_probability = 0.5; ///< probability of that reversal; seed: 1/2
};

/// docking (seed §2.2.2)
struct DockParams {
  bool enabled = true;              ///< test collisions for docking at all
  double d_max_cm = 0.24;           ///< largest projection of the centre offset on the normal (cm); seed: 0.24
  double l_max_cm = 0.4;            ///< largest lateral misalignment of the face centres (cm); seed: 0.4
  double delta_max_deg = 7;         ///< largest deviation of the normals from anti-parallel (deg); seed: 7
  double stop = 0.01;               ///< dock joint stops, both axes (rad); seed: +-0.01
  double fmax = 50;                 ///< dock joint holding torque (N m); seed: 50
  double switch_time = 0.5;         ///< time a docked module spends in mode 1 braking before mode 2 (s)
  std::string hold = "motor";       ///< how the dock's motor holds (docs/model.md, "Holding still"): "motor",
                                    ///< velocity 0 (the seed's; on quickstep it creeps to the stops), or
                                    ///< "servo", velocity = -hold_erp * angle / step each step
  double hold_erp = 0.5;            ///< hold "servo": share of the angle corrected per step (1)
  std::string face_rule = "point";  ///< which face a contact is credited to (docs/model.md, "Docking"): "point",
                                    ///< the box side nearest the mean contact point (as before), or "normal",
                                    ///< the side whose normal lies closest to the contact normal
};

/// The first of the holding and docking choices (dock.hold, dock.face_rule, module.brake) that names nothing known,
/// as (key, message); an empty key when all are known
inline std::pair<std::string, std::string> hold_choice_problem(const DockParams& d, const ModuleParams& m) {
  if (d.hold != "motor" && d.hold != "servo") return {"dock.hold", "'" + d.hold + "' is not \"motor\" or \"servo\""};
  if (d.face_rule != "point" && d.face_rule != "normal")
    return {"dock.face_rule", "'" + d.face_rule + "' is not \"point\" or \"normal\""};
  if (m.brake != "motor" && m.brake != "servo")
    return {"module.brake", "'" + m.brake + "' is not \"motor\" or \"servo\""};
  return {};
}

/// the assembly experiment (seed §2.2.2): modules dropped in the arena, wandering for a while
struct AssemblyParams {
  int modules = 25;                 ///< number of modules; seed: 25
  double time = 300;                ///< simulated duration (s); seed: 300
  std::uint64_t seed = 1;           ///< experiment seed; every random stream is derived from it
  double sample_interval = 1.0;     ///< metrics time-series interval (s)
  double min_spacing = 0.09;        ///< smallest distance between two module centres at placement (m)
  bool legs = true;                 ///< build the stick-wheels (false: no wheel bodies at all)
};

/// oscillator networks (seed ch. 3): integration and the adaptive algorithm; x is a joint angle (rad)
struct CpgParams {
  double step = 0.001;              ///< output step of a network (s); the physics step, seed: 1 ms
  double abs_tol = 1e-9;            ///< RKF45 absolute tolerance (rad)
  double rel_tol = 1e-9;            ///< RKF45 relative tolerance
  double amplitude_floor = 1e-6;    ///< Gamma normalisation uses max(A_j, floor sqrt(E_j)) (1)
  double max_amplitude = 10;        ///< an amplitude above this many sqrt(E) counts as diverged (1)
  double alpha = 2;                 ///< attraction to the limit cycle (1); seed: 2
  double eta = 1e-3;                ///< learning rate per error sample (1); seed: 0.001
  double interval = 0.01;           ///< time between two error samples (s); seed silent, docs/oscillators.md
  double momentum = 0.7;            ///< share of the previous weight change kept (1); seed: 0.7
  bool epoch_updating = true;       ///< apply the accumulated changes once per epoch; seed: on
  double epoch = 0.1;               ///< epoch length (s), at most one period; seed: 0.1
  std::string link_type = "c";      ///< "a" forward, "b" recurrent, "c" tied recurrent (seed Fig 3.1); seed: c
  bool tied_backward_error = false; ///< type c: also descend E_j through the tie (false: E_i only, the seed's)
  double amplitude_gain = 0;        ///< lambda of the amplitude term of the error (1); 0 = the seed's error
  double amplitude_control = 0;     ///< rate of the amplitude regulation (1/s); 0 = the seed's oscillator
  std::string adapt_rule = "seed";  ///< adaptive links: "seed" (Eq 3.8-3.11) or "phase" (docs/oscillators.md §9)
  /// closed loop (docs/locomotion.md, "Sensory feedback"): gain sigma of the Tegotae phase feedback
  /// dpsi/dt = 2 pi nu - sigma N cos(psi) of every yaw oscillator (axis 0), N the module's short-part ground contact
  /// (rad/s); 0 = open loop, the seed's oscillator
  double feedback_yaw = 0;
  double feedback_pitch = 0;        ///< the same gain for every pitch oscillator (axis 1) (rad/s); 0 = open loop
};

/// the quadruped gait-transition experiment (seed §3.5); phases are phi_ij in cycles
struct GaitsParams {
  double frequency = 1;             ///< oscillator frequency (Hz); seed: 1
  double amplitude_deg = 15;        ///< limit-cycle amplitude sqrt(E) (deg); seed: 15
  double x_ref_deg = 0;             ///< reference position (deg); seed: 0
  double walk_12 = 0.75, walk_43 = 0.75, walk_14 = 0.5;    ///< walk (cycles); seed Table 3.1(a)
  double trot_12 = 0.5, trot_43 = 0.5, trot_14 = 0.5;      ///< trot (cycles); seed Table 3.1(a)
  double bound_12 = 0.5, bound_43 = 0.5, bound_14 = 0.0;   ///< bound (cycles); seed Table 3.1(a)
  int trials = 20;                  ///< trials per ordered transition
  std::uint64_t seed = 1;           ///< experiment seed; every trial's stream is derived from it
  double tolerance = 0.05;          ///< largest |phase difference - target| counted as converged (cycles)
  double hold = 1.0;                ///< time the tolerance must hold without a break (s)
  double max_time = 30;             ///< a transition not converged this long after the switch failed (s)
  double start_time = 120;          ///< longest wait for the first gait from random phases (s)
  int start_attempts = 5;           ///< fresh random starts tried before a trial is given up
  double settle = 5;                ///< time kept in the first gait after it converged (s)
  double jitter = 1;                ///< the switch comes a further uniform [0, jitter) later (s)
  double improved_control = 1;      ///< amplitude_control of the improved variant run beside (1/s)
  double improved_gain = 0;         ///< amplitude_gain of the improved variant (1); both 0: no such run
  double drift_time = 60;           ///< length of each amplitude-drift run after convergence, one per gait (s)
  double demo_segment = 15;         ///< time spent in each gait of a recorded back-and-forth demo (s)
  double sample_interval = 0.01;    ///< time-series sampling (s)
};

/// locomotion of an assembled group and the honesty of its fitness (seed ch. 4; docs/locomotion.md)
struct LocomotionParams {
  double frequency = 1;             ///< oscillator frequency (Hz); seed: 1
  std::string solver = "step";      ///< physics solver while a group moves (docs/model.md: quickstep sags)
  double arena_radius = 20;         ///< the wall is this far away: the group walks on open ground (m)
  double settle = 1;                ///< joints hold still first, so the group comes to rest (s)
  double transition = 2;            ///< targets blend from holding to the oscillators over this time (s), §4.2
  double eval_time = 20;            ///< distance measured over this time after the transition (s); seed: 20 / 30
  int pretest_cycles = 10;          ///< Eq 3.5 networks run alone this many cycles first (seed §4.1.1)
  double saturation_margin = 0.2;   ///< pre-test: an output beyond joint limit + this saturates (rad)
  double angle_margin = 0.2;        ///< oscillators keep this far inside the joint limit (rad); docs/locomotion.md
  double init_offset = 0.1;         ///< network start: x = x~ + this share of sqrt(E), v = 0 (1)
  bool allow_artifacts = false;     ///< true: only explosions and diverging networks score 0 (the seed's)
  double max_rise = 0.04;           ///< centre of mass may rise this much above its settled height (m)
  double max_vertical_speed = 0.5;  ///< centre of mass vertical speed bound (m/s)
  double max_airborne = 0.15;       ///< longest time with no box on the ground (s)
  double max_depth = 0.004;         ///< deepest contact penetration allowed (m)
  double max_joint_excess = 0.1;    ///< a joint may pass its limit by this much (rad)
  double max_dock_gap = 0.003;      ///< a docked part may move this far from its docked pose (m)
  double half_step_tolerance = 0.3; ///< each finer-step re-run may differ by this share of the distance (1)
  double half_step_min = 0.1;       ///< the finer-step re-runs are done for distances above this (m)
  int step_checks = 2;              ///< re-runs at the step halved 1..this many times (h/2, h/4, ...); 0: none
  /// layout of the phase encoding's genome: "seed" (one target per link, 9n - 4 genes), "per_oscillator" (one
  /// phase per oscillator, targets their differences) or "tree" (targets of a spanning tree's links only)
  std::string phase_genome = "seed";
  /// which evaluations of an optimiser run do the finer-step re-runs: "every" one whose distance passes
  /// half_step_min, or only the "best": a gait whose full-step distance beats the best fitness the run had before
  /// the gait's batch (docs/locomotion.md, "Which evaluations re-run"). `modloco evaluate` always checks fully
  std::string step_check_policy = "every";
  /// end an evaluation (or a finer-step re-run) at the first step after which one of the honesty checks above has
  /// fired: its fitness is 0 whatever follows, so the rest of the run is not simulated. The same verdict and fitness,
  /// fewer simulated seconds; the reason names the first check in the table order among those fired by then, and the
  /// distance of such a gait is not measured (0). docs/locomotion.md, "Ending a rejected run early"
  bool stop_on_reject = false;
  /// what the finer-step re-runs keep of the physics: "stiffer" keeps ERP and CFM as numbers, so each halving of
  /// the step makes every contact spring and joint correction twice as stiff (ODE's per-step meaning); "same"
  /// recomputes them so that the springs and dampers stay those of the full step (finer_step in model.hpp)
  std::string finer_springs = "stiffer";
};

/// every parameter of one scenario
struct Scenario {
  ModuleParams module;
  WorldParams world;
  WanderParams wander;
  DockParams dock;
  AssemblyParams assembly;
  CpgParams cpg;
  LocomotionParams locomotion;
  GaitsParams gaits;
};

}  // namespace modloco
