// The closed loop (docs/locomotion.md, "Sensory feedback"): the Tegotae term moves an oscillator's phase only while
// its module's short part is loaded, does nothing with gain 0, reaches off-line evaluation (Eq 4.1 and Eq 3.5
// oscillators) and on-line learning, and gains outside their range are refused.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "locomotion/feedback.hpp"
#include "modloco/config.hpp"
#include "modloco/learn.hpp"
#include "modloco/locomotion.hpp"
#include "modloco/optim/gait_problem.hpp"

using namespace modloco;

namespace {
const std::string kGroup = std::string(MODLOCO_SOURCE_DIR) + "/data/groups/chain4.json";

Scenario short_scenario(double yaw, double pitch) {
  Scenario s;
  s.locomotion.settle = 0.5;
  s.locomotion.transition = 0.5;
  s.locomotion.eval_time = 2;
  s.locomotion.step_checks = 0;
  s.cpg.feedback_yaw = yaw;
  s.cpg.feedback_pitch = pitch;
  return s;
}
// every pitch joint swings 0.5 rad with a quarter-cycle lag per module, yaw joints still (harmonic genes)
std::vector<double> wave(int modules) {
  std::vector<double> g;
  for (int m = 0; m < modules; ++m)
    for (int axis = 0; axis < 2; ++axis) {
      g.push_back(axis == 1 ? 0.6 : 0);
      g.push_back(std::fmod(0.25 * m, 1.0));
      g.push_back(0.5);
    }
  return g;
}
}  // namespace

TEST(Feedback, TheTermActsOnlyWhileTheShortPartTouchesTheGround) {
  Scenario s;
  s.world.solver = "step";
  World w(s);
  w.add_module(0, 0, 0, false, Mode::external);
  detail::PhaseFeedback fb(locomotion_cpg(s.cpg, 0.001));
  fb.pitch = 2;
  fb.yaw = -3;
  // no collision pass yet: nothing touched the ground, so no load and no term
  EXPECT_EQ(fb.rate(w, 0, 0.3), 0);
  EXPECT_EQ(fb.rate(w, 1, 0.3), 0);
  w.step();
  ASSERT_TRUE(Observation(w, 0).touches_ground(Part::short_part));
  // loaded: -sigma cos(psi), each axis with its own gain
  EXPECT_DOUBLE_EQ(fb.rate(w, 1, 0.3), -2 * std::cos(0.3));
  EXPECT_DOUBLE_EQ(fb.rate(w, 0, 0.3), 3 * std::cos(0.3));
  // gain 0 does nothing, loaded or not
  detail::PhaseFeedback off(locomotion_cpg(Scenario{}.cpg, 0.001));
  EXPECT_FALSE(off.on());
  EXPECT_EQ(off.rate(w, 0, 0.3), 0);
  EXPECT_EQ(off.rate(w, 1, 0.3), 0);
}

TEST(Feedback, ClosedLoopChangesTheGaitOfEveryEncodingAndGainZeroIsTheOpenLoop) {
  const Scenario open = short_scenario(0, 0);
  const WorldState g = optim::load_gait_group(kGroup, open);
  const std::vector<double> genes = wave(4);
  const Evaluation e0 = evaluate_genes(open, g, Encoding::harmonic, genes);
  // an explicit zero is the open loop, bit for bit
  const Evaluation z = evaluate_genes(short_scenario(-0.0, 0), g, Encoding::harmonic, genes);
  EXPECT_EQ(z.distance, e0.distance);
  EXPECT_EQ(z.max_rise, e0.max_rise);
  const Evaluation e1 = evaluate_genes(short_scenario(0, 8), g, Encoding::harmonic, genes);
  EXPECT_FALSE(e1.rejected) << e1.reason;
  EXPECT_NE(e1.distance, e0.distance) << "the contacts moved the phases, so the joints took other paths";
  // the seed's oscillator (Eq 3.5, phase encoding): the feedback turns the state on its cycle
  const Wiring w = wire_group(4, g.docks);
  const std::vector<double> phase_genes(genome_size(w, Encoding::phase), 0.6);
  const Evaluation p0 = evaluate_genes(open, g, Encoding::phase, phase_genes);
  const Evaluation p1 = evaluate_genes(short_scenario(0, 8), g, Encoding::phase, phase_genes);
  EXPECT_NE(p0.distance, p1.distance);
}

TEST(Feedback, OnLineTheFeedbackMovesThePhasesAndASnapshotCarriesThem) {
  const Scenario s = short_scenario(4, 8);
  const WorldState g = optim::load_gait_group(kGroup, s);
  MovingGroup a(s, g);
  a.run_window(wave(4), 1, 20, 0);
  const MovingGroup::Snapshot snap = a.snapshot();
  ASSERT_EQ(snap.phase_offsets.size(), 8u);
  double moved = 0;
  for (double d : snap.phase_offsets) moved += std::abs(d);
  EXPECT_GT(moved, 0) << "contacts during the window moved some phase";
  // the snapshot continues bit for bit, offsets included
  MovingGroup b(s, g, snap);
  std::vector<double> genes = wave(4);
  genes[4] = 0.9;
  const WindowResult ra = a.run_window(genes, 1, 20, 0), rb = b.run_window(genes, 1, 20, 0);
  EXPECT_EQ(ra.distance, rb.distance);
  EXPECT_EQ(a.snapshot().phase_offsets, b.snapshot().phase_offsets);
  // open loop keeps no offsets, and a closed-loop snapshot without them is refused
  const Scenario open = short_scenario(0, 0);
  MovingGroup c(open, g);
  c.run_window(wave(4), 1, 20, 0);
  EXPECT_TRUE(c.snapshot().phase_offsets.empty());
  EXPECT_THROW(MovingGroup(s, g, c.snapshot()), std::invalid_argument);
}

TEST(Feedback, GainsOutsideTheirRangeAreRefused) {
  Scenario s;
  set_param(s, "cpg.feedback_pitch", "-2.5", "--set");
  EXPECT_EQ(s.cpg.feedback_pitch, -2.5);
  EXPECT_THROW(set_param(s, "cpg.feedback_pitch", "101", "--set"), ConfigError);
  EXPECT_THROW(set_param(s, "cpg.feedback_yaw", "-1e3", "--set"), ConfigError);
  EXPECT_THROW(set_param(s, "cpg.feedback_yaw", "nan", "--set"), ConfigError);
  EXPECT_THROW(set_param(s, "cpg.feedback_yaw", "fast", "--set"), ConfigError);
  // a key added after the config hash: in the dump (and hash) only away from its default, listed in the markdown
  EXPECT_EQ(dump_toml(Scenario{}).find("feedback_yaw"), std::string::npos);
  EXPECT_NE(dump_toml(s).find("feedback_pitch = -2.5"), std::string::npos);
  EXPECT_NE(parameters_markdown().find("cpg.feedback_yaw"), std::string::npos);
}
