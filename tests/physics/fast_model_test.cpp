// The fast physics model (world.model = "fast", docs/model.md): the World behaviours the rest of modloco
// relies on hold under both models, the fast model's own pieces (driven wheel contacts, broad phase, step)
// work, and a small-scale version of its statistical validation against the reference (the full one:
// bench/validate_fast.sh).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "modloco/assembly.hpp"
#include "modloco/world.hpp"
#include "stats/two_sample.hpp"

using namespace modloco;

namespace {

Scenario quiet(const std::string& model) {
  Scenario s;
  s.world.model = model;
  s.wander.increment = 0;
  s.wander.reverse_probability = 0;
  return s;
}

double yaw_of(const Quat& q) {
  return std::atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] * q[2] + q[3] * q[3]));
}

class BothModels : public ::testing::TestWithParam<std::string> {};

}  // namespace

// each of the world's named choices refuses a name it does not know
TEST(FastModel, UnknownWorldChoicesAreRefused) {
  for (std::string WorldParams::*choice : {&WorldParams::model, &WorldParams::solver, &WorldParams::fast_solver,
                                           &WorldParams::fast_wheels, &WorldParams::step_fallback}) {
    Scenario s;
    s.world.*choice = "quick";
    EXPECT_THROW(World w(s), std::invalid_argument);
  }
}

// the wandering phase (world.solver "quickstep") runs the fast model's own solver at its own step; locomotion
// (world.solver "step") keeps world.step
TEST(FastModel, WanderingRunsTheFastSolverAtTheFastStepAndTheExactSolverKeepsWorldStep) {
  Scenario s;
  s.world.model = "fast";
  EXPECT_EQ(s.world.fast_solver, "step");  // the validated fast model (docs/performance.md)
  for (const char* solver : {"step", "quickstep"}) {
    s.world.fast_solver = solver;
    World w(s);
    EXPECT_EQ(w.model().solver, std::string(solver) == "step" ? Solver::step : Solver::quickstep);
    EXPECT_EQ(w.model().step, s.world.fast_step);
    EXPECT_EQ(w.model().iterations, s.world.fast_iterations);
    w.add_module(0, 0, 0, true);
    w.advance_to(0.1);
    EXPECT_EQ(w.steps(), static_cast<std::uint64_t>(std::llround(0.1 / s.world.fast_step)));
  }
  s.world.solver = "step";  // locomotion: its oscillators run at world.step, and so does the world
  World w(s);
  EXPECT_EQ(w.model().step, s.world.step);
  EXPECT_EQ(w.model().solver, Solver::step);
  s.world.solver = "quickstep";
  s.world.fast_solver = "exact";
  EXPECT_THROW(World bad(s), std::invalid_argument);
}

// One module, its wheels held at rim speeds 35 and 65 mm/s: wheels that roll without slipping turn it at
// (difference / track). The fast model on its exact solver does, at 20 ms; so does the reference on the exact
// solver. Quickstep does not converge on it: the reference at 20 iterations turns 13-17 % slower, the fast
// model on quickstep at 10 ms 4-11 % slower (docs/performance.md, "The fast model on the exact solver").
TEST(FastModel, TurnsAsWheelsRollingWithoutSlipOnTheExactSolver) {
  auto yaw_ratio = [](Scenario s) {
    World w(s);
    w.add_module(0, 0, 0, true, Mode::external);
    const double diff = 0.03, mean = 0.05;
    w.set_wheel_speed(0, 0, (mean - diff / 2) / s.module.wheel_radius);
    w.set_wheel_speed(0, 1, (mean + diff / 2) / s.module.wheel_radius);
    w.advance_to(1.0);
    double yaw = 0, last = yaw_of(w.body(0, Part::long_part).pose.q);
    const double t0 = w.time();
    while (w.time() < 6.0 - 1e-9) {  // 5 s, as the probe's table (at 20 ms the yaw rate settles over seconds)
      w.step();
      const double now = yaw_of(w.body(0, Part::long_part).pose.q);
      yaw += std::remainder(now - last, 2 * kPi);
      last = now;
    }
    const double track = s.module.width + 2 * s.module.wheel_gap + s.module.wheel_width;
    return yaw / (w.time() - t0) / (diff / track);
  };
  Scenario fast = quiet("fast");
  Scenario fast_quickstep = fast;
  fast_quickstep.world.fast_solver = "quickstep";  // the first fast model
  fast_quickstep.world.fast_step = 0.01;
  Scenario exact_reference = quiet("reference");
  exact_reference.world.solver = "step";
  const double f = yaw_ratio(fast), fq = yaw_ratio(fast_quickstep), r = yaw_ratio(quiet("reference")),
               re = yaw_ratio(exact_reference);
  RecordProperty("fast", std::to_string(f));
  RecordProperty("fast_quickstep", std::to_string(fq));
  RecordProperty("reference", std::to_string(r));
  RecordProperty("reference_exact", std::to_string(re));
  EXPECT_NEAR(f, 1, 0.02);
  EXPECT_NEAR(re, 1, 0.01);
  EXPECT_LT(fq, f);
}

TEST(FastModel, WheelsAreContactsOnTheLongPart) {
  World w(quiet("fast"));
  w.add_module(0, 0, 0.4, true);
  w.add_module(0.2, 0, 0, false);
  EXPECT_EQ(w.body_count(), 4);  // two boxes each: the wheels have no bodies
  EXPECT_NEAR(w.module_mass(0), 0.024 + 2 * Scenario{}.module.wheel_mass, 1e-12);
  EXPECT_THROW(w.body(1, Part::wheel_left), std::out_of_range);
  // the wheel poses readers see: at the axle, fixed to the long part
  const BodyState l = w.body(0, Part::long_part), wl = w.body(0, Part::wheel_left);
  const Pose rel = relative(l.pose, wl.pose);
  const ModuleParams m;
  EXPECT_NEAR(rel.pos[0], m.wheel_axle_x, 1e-12);
  EXPECT_NEAR(rel.pos[1], m.width / 2 + m.wheel_gap + m.wheel_width / 2, 1e-12);
  EXPECT_NEAR(rel.pos[2], 0, 1e-12);
  EXPECT_NEAR(w.body(0, Part::wheel_right).pose.pos[2], m.wheel_radius, 1e-12);
}

// world.fast_wheels = "bodies" keeps the reference's wheel bodies on motor hinges inside the fast model (its
// broad phase, step and contacts otherwise), so the fast model's pieces can be judged one at a time
TEST(FastModel, WheelBodiesCanBeKeptAndBadWheelsAreRefused) {
  // at the reference's step and iterations (wheel bodies need the short step: at 10 ms they barely roll)
  auto roll = [](const std::string& model) {
    Scenario s = quiet(model);
    s.world.fast_wheels = "bodies";
    s.world.fast_solver = s.world.solver;
    s.world.fast_step = s.world.step;
    s.world.fast_iterations = s.world.iterations;
    World w(s);
    w.add_module(0, 0, 0, true, Mode::external);
    EXPECT_EQ(w.body_count(), 4);
    w.set_wheel_speed(0, 0, 3);
    w.set_wheel_speed(0, 1, 3);
    w.advance_to(1.0);
    EXPECT_DOUBLE_EQ(w.wheel_command(0, 0), 3);
    EXPECT_GT(std::abs(w.body(0, Part::wheel_left).angvel[1]), 1);  // the wheel bodies turn
    return w.body(0, Part::long_part).pose.pos[0];
  };
  const double fast = roll("fast"), reference = roll("reference");
  RecordProperty("fast_m", std::to_string(fast));
  RecordProperty("reference_m", std::to_string(reference));
  EXPECT_GT(reference, 0.02);
  EXPECT_NEAR(fast, reference, 0.05 * reference);  // only the broad phase differs
  Scenario s = quiet("fast");
  s.world.fast_wheels = "spheres";
  EXPECT_THROW(World bad(s), std::invalid_argument);
}

// the driven contacts move the module as the wheel motors do: at the rim speed, forwards for a positive
// speed, turning on the spot for opposite speeds
class DrivenWheels : public ::testing::TestWithParam<std::string> {};

TEST_P(DrivenWheels, MoveTheModuleAtTheRimSpeed) {
  const ModuleParams m;
  Scenario fast = quiet("fast");
  fast.world.fast_wheels = GetParam();
  World w(fast);
  w.add_module(0, 0, 0, true, Mode::external);
  w.set_wheel_speed(0, 0, 3);
  w.set_wheel_speed(0, 1, 3);
  EXPECT_EQ(w.wheel_command(0, 0), 0.0);  // not yet applied
  w.advance_to(1.0);
  EXPECT_EQ(w.wheel_command(0, 0), 3.0);
  EXPECT_EQ(w.wheel_command(0, 1), 3.0);
  const BodyState b = w.body(0, Part::long_part);
  EXPECT_NEAR(b.linvel[0], 3 * m.wheel_radius, 0.1 * 3 * m.wheel_radius);
  EXPECT_GT(b.pose.pos[0], 0.5 * 3 * m.wheel_radius);
  EXPECT_NEAR(b.pose.pos[1], 0, 0.003);

  World spin(fast);
  spin.add_module(0, 0, 0, true, Mode::external);
  spin.set_wheel_speed(0, 0, -3);  // left backwards, right forwards: turns left (counter-clockwise)
  spin.set_wheel_speed(0, 1, 3);
  spin.advance_to(0.5);
  const double track = m.width + 2 * m.wheel_gap + m.wheel_width;
  const double ideal = 2 * 3 * m.wheel_radius / track * 0.5;  // rad, without the skid's drag
  const double turned = yaw_of(spin.body(0, Part::long_part).pose.q);
  EXPECT_GT(turned, 0.6 * ideal);
  EXPECT_LT(turned, 1.05 * ideal);
  // it turns about the middle of its axle (0.5 cm behind the long part's centre), which stays nearly in place
  const Pose lp = spin.body(0, Part::long_part).pose;
  const Vec3 axle = compose(lp, {{m.wheel_axle_x, 0, 0}, {1, 0, 0, 0}}).pos;
  EXPECT_LT(std::hypot(axle[0] - m.wheel_axle_x, axle[1]), 0.005);
}

// spheres (the default) and the wheels' own cylinders, both fixed to the long part
INSTANTIATE_TEST_SUITE_P(FastModel, DrivenWheels, ::testing::Values("driven", "cylinders"));

TEST(FastModel, FreeWandererKeepsTheReferenceSpeed) {
  // both models: one wanderer driving straight at wander.avg_speed, its speed after a second of settling
  double speed[2];
  for (int k = 0; k < 2; ++k) {
    World w(quiet(k == 0 ? "reference" : "fast"));
    w.add_module(0, 0, 0.3, true);
    w.advance_to(1.0);
    const Vec3 p0 = w.body(0, Part::long_part).pose.pos;
    w.advance_to(3.0);
    speed[k] = norm(w.body(0, Part::long_part).pose.pos - p0) / 2;
  }
  EXPECT_NEAR(speed[0], Scenario{}.wander.avg_speed, 0.005);
  EXPECT_NEAR(speed[1], speed[0], 0.05 * speed[0]);
}

TEST(FastModel, RunsAreDeterministicAndWorldsContinueFromTheirState) {
  Scenario s;
  s.world.model = "fast";
  s.assembly.modules = 10;
  s.world.arena_radius = 0.25;
  s.dock.l_max_cm = 1.0;
  s.dock.delta_max_deg = 20;
  auto a = make_assembly_world(s);
  auto b = make_assembly_world(s);
  a->advance_to(20);
  b->advance_to(10);  // a canonical instant (world.canonical_interval = 1 s)
  World c(s, b->state());
  b->advance_to(20);
  c.advance_to(20);
  const WorldState sa = a->state(), sb = b->state(), sc = c.state();
  ASSERT_FALSE(sa.docks.empty()) << "the scene should dock within 20 s";
  ASSERT_EQ(sa.docks.size(), sb.docks.size());
  ASSERT_EQ(sa.docks.size(), sc.docks.size());
  for (std::size_t m = 0; m < sa.modules.size(); ++m)
    for (int p = 0; p < kParts; ++p) {
      EXPECT_EQ(sa.modules[m].bodies[p].pose.pos, sb.modules[m].bodies[p].pose.pos);
      EXPECT_EQ(sa.modules[m].bodies[p].pose.pos, sc.modules[m].bodies[p].pose.pos)
          << "module " << m << " part " << p;
      EXPECT_EQ(sa.modules[m].bodies[p].pose.q, sc.modules[m].bodies[p].pose.q);
    }
}

// ---- what the rest of modloco relies on, under both models ----

TEST_P(BothModels, HeadOnModulesDockAndStopTheirWheels) {
  World w(quiet(GetParam()));
  w.add_module(0, 0, 0, true);
  w.add_module(0.16, 0, kPi, true);
  w.advance_to(2.0);
  ASSERT_EQ(w.docks().size(), 1u);
  const Dock d = w.docks()[0];
  EXPECT_EQ(d.a.face, Face::short_front);
  EXPECT_EQ(d.b.face, Face::short_front);
  w.advance_to(d.time + Scenario{}.dock.switch_time + 1.0);
  for (int m = 0; m < 2; ++m) {
    EXPECT_EQ(w.mode(m), Mode::external);
    EXPECT_EQ(w.wheel_command(m, 0), 0.0);
    EXPECT_LT(norm(w.body(m, Part::long_part).linvel), 0.01);
  }
  Vec3 c1, n1, c2, n2;
  w.face_world(0, Face::short_front, c1, n1);
  w.face_world(1, Face::short_front, c2, n2);
  EXPECT_LT(norm(c2 - c1), 0.004);
  EXPECT_FALSE(w.exploded());
  EXPECT_EQ(w.solver_messages(), 0u);
}

TEST_P(BothModels, MisalignedApproachCollidesWithoutDocking) {
  World w(quiet(GetParam()));
  w.add_module(0, 0, 0, true);
  w.add_module(0.16, 0.01, kPi, true);
  w.advance_to(1.5);
  EXPECT_EQ(w.docks().size(), 0u);
  EXPECT_GT(w.docking_stats().refused_l, 0u);
}

// on the exact solver, as locomotion moves groups (under quickstep at the fast step see the next test)
TEST_P(BothModels, MotorReachesItsTargetAndPassiveJointIsFree) {
  Scenario s = quiet(GetParam());
  s.world.solver = "step";
  World w(s);
  w.add_module(0, 0, 0, false, Mode::external);
  w.add_module(0.2, 0, 0, false, Mode::external);
  w.set_passive(0, false);
  w.set_passive(1, true);
  w.set_joint_target(0, 0, 0.6);
  w.set_joint_target(0, 1, 0.5);
  w.set_joint_target(1, 1, -1.0);  // ignored while passive
  w.advance_to(0.5);
  EXPECT_NEAR(w.joint_angle(0, 0), 0.6, 0.01);
  EXPECT_NEAR(w.joint_angle(0, 1), 0.5, 0.01);
  EXPECT_NEAR(w.joint_angle(1, 1), 0.0, 0.02);
  EXPECT_FALSE(w.exploded());
}

// Why the fast model docked more (docs/performance.md): ODE's ERP and CFM act per step, so at 10 ms the
// reference's contact_erp 0.2 and contact_cfm 1e-5 make a contact spring ten times softer with the same damper,
// and an overlap of two boxes relaxes over about 4 steps (kd / kp = 40 ms) instead of 4 ms. Two legless modules
// set 1 mm into each other (box against box, docking off): the overlap left after 30 ms. With the contacts
// scaled (world.fast_box_contacts_scaled; off by default) it is gone as in the reference; without, most of it is left.
namespace {
double overlap_left_after(const std::string& model, bool scaled, double t) {
  Scenario s = quiet(model);
  s.dock.enabled = false;
  s.world.fast_box_contacts_scaled = scaled;
  s.world.fast_step = 0.01;  // the step this was found at (the first fast model's)
  World w(s);
  const ModuleParams& m = s.module;
  const double overlap = 0.001;
  // b behind a, same heading: b's long_rear face 1 mm inside a's short_front face
  const double xb = m.long_length / 2 + m.short_length + m.long_length / 2 - overlap;
  w.add_module(0, 0, 0, false, Mode::external);
  w.add_module(xb, 0, 0, false, Mode::external);
  w.advance_to(t);
  const double front_a = w.body(0, Part::short_part).pose.pos[0] + m.short_length / 2;
  const double rear_b = w.body(1, Part::long_part).pose.pos[0] - m.long_length / 2;
  EXPECT_FALSE(w.exploded());
  return std::max(0.0, front_a - rear_b) / overlap;
}
}  // namespace

TEST(FastModel, BoxOverlapRelaxesAsFastAsInTheReference) {
  const double ref = overlap_left_after("reference", true, 0.03);
  const double scaled = overlap_left_after("fast", true, 0.03);
  const double plain = overlap_left_after("fast", false, 0.03);
  RecordProperty("overlap_left_reference", std::to_string(ref));
  RecordProperty("overlap_left_fast_scaled", std::to_string(scaled));
  RecordProperty("overlap_left_fast_plain", std::to_string(plain));
  // reference: 0.8 of the overlap is left after each 1 ms step (ERP 0.2), fast scaled: 0.29 after each 10 ms step
  // (ERP 0.71); plain: 0.8 after each 10 ms step, about half after 30 ms
  EXPECT_LT(ref, 0.05);
  EXPECT_LT(scaled, 0.05);
  EXPECT_GT(plain, 0.3);
}

// The fast model's known limit on quickstep (docs/model.md): at its 10 ms step a legless module lying on the
// ground is not quite at rest; its passive joint wanders by a few hundredths of a radian (measured up to 0.05 rad
// in 2 s; the reference: below 0.001). On the fast model's exact solver it lies still.
TEST(FastModel, LeglessModuleAtRestUnderQuickstepWobblesLittle) {
  auto worst_angle = [](const std::string& solver) {
    Scenario s = quiet("fast");
    s.world.fast_solver = solver;
    s.world.fast_step = 0.01;
    World w(s);
    w.add_module(0.2, 0, 0, false, Mode::external);
    double worst = 0;
    for (double t = 0.1; t <= 2.0 + 1e-9; t += 0.1) {
      w.advance_to(t);
      worst = std::max({worst, std::abs(w.joint_angle(0, 0)), std::abs(w.joint_angle(0, 1))});
    }
    EXPECT_NEAR(w.body(0, Part::long_part).pose.pos[2], Scenario{}.module.height / 2, 0.001);
    EXPECT_FALSE(w.exploded());
    return worst;
  };
  const double quickstep = worst_angle("quickstep"), exact = worst_angle("step");
  RecordProperty("largest_passive_angle_rad", std::to_string(quickstep));
  RecordProperty("largest_passive_angle_rad_exact", std::to_string(exact));
  EXPECT_LT(quickstep, 0.1);
  EXPECT_LT(exact, 0.001);
}

// a legless chain on the exact solver, as locomotion runs it: the motors lift it as in the reference, and the
// contact statistics locomotion checks are reported
TEST_P(BothModels, LeglessChainIsLiftedOnTheExactSolver) {
  Scenario s = quiet(GetParam());
  s.world.solver = "step";
  World w(s);
  for (int i = 0; i < 6; ++i) w.add_module(0.07 * i, 0, 0, false, Mode::external);
  for (int i = 0; i + 1 < 6; ++i) w.attach(i, Face::short_front, i + 1, Face::long_rear);
  EXPECT_EQ(w.body_count(), 12);
  w.pin(0);
  for (int i = 0; i < 6; ++i) w.set_passive(i, false);
  w.advance_to(0.2);
  EXPECT_GT(w.contact_stats().ground_box_pairs, 0);
  EXPECT_GT(w.contact_stats().max_depth, 0.0);
  EXPECT_LT(w.contact_stats().max_depth, 0.002);
  w.set_joint_target(0, 1, 0.3);
  w.advance_to(0.7);
  EXPECT_NEAR(w.joint_angle(0, 1), 0.3, 0.02);
  EXPECT_FALSE(w.exploded());
  EXPECT_EQ(w.solver_messages(), 0u);
}

TEST_P(BothModels, ModulesStayInsideTheWall) {
  Scenario s;
  s.world.model = GetParam();
  s.assembly.modules = 5;
  s.world.arena_radius = 0.15;
  s.dock.enabled = false;
  auto w = make_assembly_world(s);
  double r_max = 0;
  for (double t = 0.5; t <= 10; t += 0.5) {
    w->advance_to(t);
    for (int m = 0; m < w->module_count(); ++m) {
      const Vec3 p = w->body(m, Part::long_part).pose.pos;
      r_max = std::max(r_max, std::hypot(p[0], p[1]));
    }
  }
  EXPECT_LT(r_max, s.world.arena_radius);
  EXPECT_GT(r_max, s.world.arena_radius - 0.05);  // they do reach the wall
  EXPECT_FALSE(w->exploded());
}

INSTANTIATE_TEST_SUITE_P(Models, BothModels, ::testing::Values("reference", "fast"));

// The validation at a small scale: a crowded arena with loose docking, so that docks form within seconds. The
// reference is expensive, so few reference runs against many fast ones; the three docking metrics at the end
// must not differ at 5 % (Holm over the three Welch tests and over the three Mann-Whitney tests). The design
// was fixed before it was first run; the full validation is bench/validate_fast.sh (docs/performance.md).
TEST(FastModel, SmallScaleValidationAgainstTheReference) {
  constexpr int kRef = 4, kFast = 16;
  std::vector<double> metric[2][3];
  for (int model = 0; model < 2; ++model)
    for (int k = 0; k < (model == 0 ? kRef : kFast); ++k) {
      Scenario s;
      s.world.model = model == 0 ? "reference" : "fast";
      s.assembly.modules = 6;
      s.world.arena_radius = 0.18;
      s.dock.l_max_cm = 1.0;
      s.dock.delta_max_deg = 20;
      s.assembly.seed = static_cast<std::uint64_t>(model * 1000 + k + 1);
      auto w = make_assembly_world(s);
      const AssemblyRun r = run_assembly(*w, 15.0);
      ASSERT_FALSE(r.exploded) << r.explosion;
      metric[model][0].push_back(r.final_metrics.components);
      metric[model][1].push_back(r.final_metrics.mean_group_size);
      metric[model][2].push_back(r.final_metrics.mean_connections_per_module);
    }
  EXPECT_GT(stats::mean(metric[0][2]), 0) << "no docks in the reference: the test would be vacuous";
  EXPECT_GT(stats::mean(metric[1][2]), 0) << "no docks in the fast model";
  std::vector<stats::Comparison> family;
  for (int i = 0; i < 3; ++i) family.push_back(stats::compare(metric[0][i], metric[1][i]));
  stats::holm(family, &stats::Comparison::p_welch, &stats::Comparison::p_welch_holm);
  stats::holm(family, &stats::Comparison::p_mw, &stats::Comparison::p_mw_holm);
  const char* names[] = {"components", "mean group size", "connections per module"};
  for (int i = 0; i < 3; ++i) {
    const stats::Comparison& c = family[i];
    RecordProperty(std::string(names[i]) + " ref/fast",
                   std::to_string(c.m_ref) + "/" + std::to_string(c.m_fast));
    EXPECT_GE(c.p_welch_holm, 0.05) << names[i] << ": reference " << c.m_ref << " ± " << c.sd_ref << ", fast "
                                    << c.m_fast << " ± " << c.sd_fast;
    EXPECT_GE(c.p_mw_holm, 0.05) << names[i] << ": reference " << c.m_ref << ", fast " << c.m_fast;
  }
}
