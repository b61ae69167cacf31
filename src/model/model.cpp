// Scenario -> Model: the one place that works out the effective step, solver and contact constants.
#include "modloco/model.hpp"

#include <cmath>
#include <stdexcept>
#include <tuple>
#include <utility>

namespace modloco {

namespace {

void check_choices(const WorldParams& w) {
  if (const auto [key, message] = world_choice_problem(w); !key.empty())
    throw std::invalid_argument(key + ": " + message);
}

// ODE's ERP and CFM act per step: a contact with (erp, cfm) at step h is a spring kp = erp / (h cfm) and a damper
// kd = (1 - erp) / cfm. The (erp, cfm) of spring kp and damper kd at step h
std::pair<double, double> erp_cfm_of(double kp, double kd, double h) {
  const double hk = h * kp;
  return {hk / (hk + kd), 1 / (hk + kd)};
}

// the (erp, cfm) that give at step h2 the spring and damper (erp, cfm) give at step h (docs/performance.md, "Why
// the fast model docked more"); a rigid contact (cfm 0) is left as it is.
std::pair<double, double> same_spring_at(double erp, double cfm, double h, double h2) {
  if (cfm <= 0 || h == h2) return {erp, cfm};
  return erp_cfm_of(erp / (h * cfm), (1 - erp) / cfm, h2);
}

// the fast model with quickstep (the wandering phase) takes its own solver, step and iteration count; with the
// exact solver (locomotion) it keeps world.step (docs/model.md)
bool own_fast_step(const WorldParams& w) {
  check_choices(w);
  return w.model == "fast" && w.solver == "quickstep";
}

Solver solver_of(const std::string& name) { return name == "step" ? Solver::step : Solver::quickstep; }

}  // namespace

double effective_step(const WorldParams& w) { return own_fast_step(w) ? w.fast_step : w.step; }

const char* effective_step_key(const WorldParams& w) {
  return effective_step(w) == w.step ? "world.step" : "world.fast_step";
}

Model compile_model(const Scenario& s) {
  const WorldParams& w = s.world;
  check_choices(w);
  if (const auto [key, message] = hold_choice_problem(s.dock, s.module); !key.empty())
    throw std::invalid_argument(key + ": " + message);
  Model m;
  m.scenario = s;
  m.engine = w.engine == "mujoco" ? EngineKind::mujoco : EngineKind::ode;
  m.physics = w.model == "fast" ? PhysicsModel::fast : PhysicsModel::reference;
  m.fast = m.physics == PhysicsModel::fast;
  m.fast_wheels = w.fast_wheels == "cylinders" ? FastWheels::cylinders
                  : w.fast_wheels == "bodies"  ? FastWheels::bodies
                                               : FastWheels::driven;
  m.driven = m.fast && m.fast_wheels != FastWheels::bodies;
  m.step_fallback = w.step_fallback == "none" ? StepFallback::none : StepFallback::quickstep;
  const bool own = own_fast_step(w);
  m.step = effective_step(w);
  m.solver = solver_of(own ? w.fast_solver : w.solver);
  m.iterations = own ? w.fast_iterations : w.iterations;
  m.max_contacts = m.fast ? w.fast_max_contacts : w.max_contacts;
  if (m.fast && (s.wander.period < m.step || s.assembly.sample_interval < m.step))
    throw std::invalid_argument("world.fast_step: longer than wander.period or assembly.sample_interval");
  std::tie(m.box_erp, m.box_cfm) = std::pair{w.contact_erp, w.contact_cfm};
  if (m.fast && w.fast_box_contacts_scaled)
    std::tie(m.box_erp, m.box_cfm) = same_spring_at(w.contact_erp, w.contact_cfm, w.step, m.step);
  std::tie(m.ground_erp, m.ground_cfm) = std::pair{w.contact_erp, w.contact_cfm};
  if (w.ground_spring > 0) std::tie(m.ground_erp, m.ground_cfm) = erp_cfm_of(w.ground_spring, w.ground_damper, m.step);
  m.canonical_steps = static_cast<std::uint64_t>(std::llround(w.canonical_interval / m.step));
  m.dock_hold = s.dock.hold == "servo" ? DockHold::servo : DockHold::motor;  // names checked above
  m.brake = s.module.brake == "servo" ? Brake::servo : Brake::motor;
  m.face_rule = s.dock.face_rule == "normal" ? FaceRule::normal : FaceRule::point;
  return m;
}

Scenario finer_step(const Scenario& s) {
  Scenario f = s;
  const double h = s.world.step, h2 = h / 2;
  f.world.step = h2;
  if (s.locomotion.finer_springs == "same") {
    std::tie(f.world.erp, f.world.cfm) = same_spring_at(s.world.erp, s.world.cfm, h, h2);
    std::tie(f.world.contact_erp, f.world.contact_cfm) = same_spring_at(s.world.contact_erp, s.world.contact_cfm, h, h2);
    f.dock.hold_erp = s.dock.hold_erp / 2;  // velocity = -hold_erp * angle / step: the same rate at half the step
    f.module.brake_erp = s.module.brake_erp / 2;
  }
  return f;
}

}  // namespace modloco
