#pragma once
/// The compiled model: a Scenario turned once into what a world runs — named choices as enums, the effective
/// physics step and every constant derived from the parameters worked out here and nowhere else. Immutable once
/// made; one model can drive many worlds (docs/architecture.md).
#include <cstdint>

#include "modloco/params.hpp"

namespace modloco {

/// ODE's two solvers: the iterative one ("quickstep") and the exact LCP ("step")
enum class Solver { quickstep, step };
/// what the exact solver does with a step it reports failing (world.step_fallback)
enum class StepFallback { quickstep, none };
/// the physics model (world.model): the reference of docs/model.md or its cheaper fast model
enum class PhysicsModel { reference, fast };
/// the fast model's wheels (world.fast_wheels)
enum class FastWheels { driven, cylinders, bodies };
/// the physics engine a world runs on (world.engine)
enum class EngineKind { ode, mujoco };
/// how a dock holds its angles (dock.hold): ODE's speed-0 motor, or a servo back to the dock's zero angles
enum class DockHold { motor, servo };
/// how a braked module stays put (module.brake): the wheel motors at speed 0, or a servo back to where it braked
enum class Brake { motor, servo };
/// which face a contact is credited to (dock.face_rule): the side nearest the contact point, or the side facing
/// along the contact normal
enum class FaceRule { point, normal };

/// whether this build has the MuJoCo backend (CMake option MODLOCO_MUJOCO)
bool mujoco_available();

/// the physics step (s) a world made from `w` takes: world.fast_step for the fast model on quickstep (the
/// wandering phase), world.step otherwise. Throws std::invalid_argument on an unknown world.model or world.solver.
double effective_step(const WorldParams& w);
/// the key that sets effective_step(w), for messages: "world.fast_step" when it differs from world.step
const char* effective_step_key(const WorldParams& w);

/// everything a world needs from a scenario, derived once; the scenario itself is kept as given
struct Model {
  Scenario scenario;                 ///< the scenario as given (not rewritten)
  EngineKind engine = EngineKind::ode;  ///< world.engine
  PhysicsModel physics = PhysicsModel::reference;
  bool fast = false;                 ///< physics == fast
  bool driven = false;               ///< fast model without wheel bodies: the wheels are driven contacts
  FastWheels fast_wheels = FastWheels::driven;
  Solver solver = Solver::quickstep; ///< the solver the world steps with (the fast model may take its own)
  StepFallback step_fallback = StepFallback::quickstep;
  double step = 0.001;               ///< effective physics step (s)
  int iterations = 20;               ///< quickstep iterations per step
  int max_contacts = 4;              ///< contact points kept per colliding pair of geoms
  double box_erp = 0.2;              ///< ERP of contacts between two modules' boxes (1)
  double box_cfm = 1e-5;             ///< CFM of contacts between two modules' boxes (m/N per step, ODE's units)
  double ground_erp = 0.2;           ///< ERP of every contact with the environment (ground, wall, bumps)
  double ground_cfm = 1e-5;          ///< its CFM: contact_erp/cfm, or world.ground_spring/damper at `step`
  std::uint64_t canonical_steps = 0; ///< world.canonical_interval in whole steps (0: never)
  DockHold dock_hold = DockHold::motor;  ///< dock.hold
  Brake brake = Brake::motor;            ///< module.brake
  FaceRule face_rule = FaceRule::point;  ///< dock.face_rule
};

/// compile a scenario. Throws std::invalid_argument naming the key when a named choice is unknown or the fast
/// step is longer than wander.period or assembly.sample_interval (validate() reports those as ConfigError first).
Model compile_model(const Scenario& s);

/// the scenario of the next finer-step re-run of the honesty check: world.step halved. With
/// locomotion.finer_springs = "same" the per-step constants are recomputed so that every ERP/CFM pair (the global
/// one of joints and stops, the contacts') keeps the spring and damper it had at s's step, and the servo holds'
/// per-step shares (dock.hold_erp, module.brake_erp) keep their rate; with "stiffer" (the default) they are kept as
/// numbers, so contacts and joints stiffen at each halving (docs/locomotion.md, "Which physics a finer step keeps")
Scenario finer_step(const Scenario& s);

}  // namespace modloco
