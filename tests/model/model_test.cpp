// The compiled model: the effective step and the derived constants worked out in one place (issue 17).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "modloco/model.hpp"

namespace modloco {
namespace {

// what an (erp, cfm) pair is at step h: ODE's spring kp = erp / (h cfm) and damper kd = (1 - erp) / cfm
double spring(double erp, double cfm, double h) { return erp / (h * cfm); }
double damper(double erp, double cfm) { return (1 - erp) / cfm; }

TEST(Model, TheFastModelOnQuickstepTakesItsOwnStepSolverAndIterations) {
  Scenario s;
  s.world.model = "fast";
  s.world.fast_step = 0.01;
  s.world.fast_solver = "quickstep";
  s.world.fast_iterations = 7;
  s.world.fast_max_contacts = 3;
  const Model m = compile_model(s);
  EXPECT_TRUE(m.fast);
  EXPECT_TRUE(m.driven);
  EXPECT_EQ(m.step, 0.01);
  EXPECT_EQ(m.solver, Solver::quickstep);
  EXPECT_EQ(m.iterations, 7);
  EXPECT_EQ(m.max_contacts, 3);
  EXPECT_EQ(m.canonical_steps, 100u);
  EXPECT_EQ(effective_step(s.world), 0.01);
  EXPECT_STREQ(effective_step_key(s.world), "world.fast_step");
  // the scenario is kept as given, not rewritten
  EXPECT_EQ(m.scenario.world.step, 0.001);
  EXPECT_EQ(m.scenario.world.solver, "quickstep");
}

TEST(Model, TheExactSolverAndTheReferenceKeepWorldStep) {
  Scenario s;
  EXPECT_EQ(compile_model(s).step, s.world.step);
  EXPECT_EQ(compile_model(s).physics, PhysicsModel::reference);
  EXPECT_STREQ(effective_step_key(s.world), "world.step");
  s.world.model = "fast";
  s.world.solver = "step";  // locomotion: the fast model keeps world.step and the exact solver
  const Model m = compile_model(s);
  EXPECT_EQ(m.step, s.world.step);
  EXPECT_EQ(m.solver, Solver::step);
  EXPECT_EQ(m.iterations, s.world.iterations);
  EXPECT_EQ(m.max_contacts, s.world.fast_max_contacts);
  s.world.fast_wheels = "bodies";
  EXPECT_FALSE(compile_model(s).driven);
  EXPECT_EQ(compile_model(s).fast_wheels, FastWheels::bodies);
}

TEST(Model, ScaledBoxContactsKeepTheSpringAndDamperOfTheReferenceStep) {
  Scenario s;
  s.world.model = "fast";
  s.world.fast_step = 0.01;
  s.world.fast_box_contacts_scaled = true;
  const Model m = compile_model(s);
  EXPECT_NEAR(spring(m.box_erp, m.box_cfm, 0.01), spring(0.2, 1e-5, 0.001), 1e-6 * spring(0.2, 1e-5, 0.001));
  EXPECT_NEAR(damper(m.box_erp, m.box_cfm), damper(0.2, 1e-5), 1e-6 * damper(0.2, 1e-5));
  EXPECT_NEAR(m.box_erp, 0.714, 1e-3);  // docs/model.md's table
  s.world.fast_box_contacts_scaled = false;
  EXPECT_EQ(compile_model(s).box_erp, s.world.contact_erp);
}

// the finer-step re-runs' scenario: "stiffer" (the default) halves the step and nothing else; "same" also recomputes
// every ERP/CFM pair so that two halvings keep the full step's springs and dampers, and halves the servo shares
TEST(Model, AFinerStepKeepsTheNumbersOrTheSpringsAsAsked) {
  Scenario s;
  s.world.erp = 0.3;  // unlike the contacts', so a swapped pair shows
  s.world.cfm = 2e-5;
  const Scenario stiff = finer_step(finer_step(s));
  EXPECT_EQ(stiff.world.step, s.world.step / 4);
  EXPECT_EQ(stiff.world.erp, s.world.erp);
  EXPECT_EQ(stiff.world.cfm, s.world.cfm);
  EXPECT_EQ(stiff.world.contact_erp, s.world.contact_erp);
  EXPECT_EQ(stiff.world.contact_cfm, s.world.contact_cfm);
  EXPECT_EQ(stiff.dock.hold_erp, s.dock.hold_erp);
  EXPECT_EQ(stiff.module.brake_erp, s.module.brake_erp);

  s.locomotion.finer_springs = "same";
  const Scenario same = finer_step(finer_step(s));
  const double h = s.world.step, h4 = same.world.step;
  EXPECT_EQ(h4, h / 4);
  for (const auto& [erp, cfm, erp4, cfm4] :
       {std::array{s.world.erp, s.world.cfm, same.world.erp, same.world.cfm},
        std::array{s.world.contact_erp, s.world.contact_cfm, same.world.contact_erp, same.world.contact_cfm}}) {
    EXPECT_NEAR(spring(erp4, cfm4, h4), spring(erp, cfm, h), 1e-9 * spring(erp, cfm, h));
    EXPECT_NEAR(damper(erp4, cfm4), damper(erp, cfm), 1e-9 * damper(erp, cfm));
    EXPECT_LT(erp4, erp);  // a softer share per step, for the same spring
  }
  // velocity = -share * error / step: the same rate at a quarter of the step
  EXPECT_DOUBLE_EQ(same.dock.hold_erp / h4, s.dock.hold_erp / h);
  EXPECT_DOUBLE_EQ(same.module.brake_erp / h4, s.module.brake_erp / h);
}

TEST(Model, AnUnknownChoiceOrAFastStepLongerThanThePeriodIsRefusedByKey) {
  Scenario s;
  s.world.step_fallback = "retry";
  try {
    compile_model(s);
    ADD_FAILURE() << "accepted world.step_fallback = retry";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("world.step_fallback: ", 0), 0u) << e.what();
  }
  s = Scenario{};
  s.world.model = "fast";
  s.world.fast_step = 1.0;  // longer than wander.period (0.5 s)
  EXPECT_THROW(compile_model(s), std::invalid_argument);
}

TEST(Model, TheHoldingAndFaceChoicesAreCompiledToEnumsOnce) {
  Scenario s;
  Model m = compile_model(s);
  EXPECT_EQ(m.dock_hold, DockHold::motor);
  EXPECT_EQ(m.brake, Brake::motor);
  EXPECT_EQ(m.face_rule, FaceRule::point);
  s.dock.hold = "servo";
  s.module.brake = "servo";
  s.dock.face_rule = "normal";
  m = compile_model(s);
  EXPECT_EQ(m.dock_hold, DockHold::servo);
  EXPECT_EQ(m.brake, Brake::servo);
  EXPECT_EQ(m.face_rule, FaceRule::normal);
  s.dock.face_rule = "edge";
  try {
    compile_model(s);
    ADD_FAILURE() << "accepted dock.face_rule = edge";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("dock.face_rule: ", 0), 0u) << e.what();
  }
}

}  // namespace
}  // namespace modloco
