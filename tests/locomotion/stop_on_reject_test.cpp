// locomotion.stop_on_reject (docs/locomotion.md, "Ending a rejected run early"): an evaluation whose honesty check
// has fired ends there, with the verdict and fitness of the run to its end and fewer simulated seconds; a gait that
// no check rejects is evaluated bit for bit as without the key.
#include <gtest/gtest.h>

#include <cmath>

#include "modloco/config.hpp"
#include "modloco/group.hpp"
#include "locomotion/chain_gaits.hpp"
#include "modloco/locomotion.hpp"

using namespace modloco;
using locomotion_test::chain_group;
using locomotion_test::travelling_wave;

TEST(StopOnReject, ARejectedRunEndsEarlyWithTheSameVerdict) {
  const WorldState g = chain_group(4);
  Scenario s;
  s.locomotion.eval_time = 5;
  s.locomotion.frequency = 6;  // the jumping exploit of gait_test.cpp: every pitch joint slammed in phase
  const double limit = s.module.joint_limit - s.locomotion.angle_margin;
  const auto slam = travelling_wave(4, limit, 0.0, limit);
  const Evaluation full = evaluate_genes(s, g, Encoding::harmonic, slam);
  ASSERT_TRUE(full.rejected);
  ASSERT_EQ(full.reason.rfind("exploded", 0), std::string::npos) << full.reason;  // an honesty check, not a blow-up
  EXPECT_FALSE(full.stopped_early);

  s.locomotion.stop_on_reject = true;
  const Evaluation early = evaluate_genes(s, g, Encoding::harmonic, slam);
  EXPECT_TRUE(early.rejected);
  EXPECT_TRUE(early.stopped_early);
  EXPECT_EQ(early.fitness, 0);
  EXPECT_EQ(early.distance, 0);  // not measured
  EXPECT_LT(early.sim_seconds, full.sim_seconds);
  EXPECT_GE(early.sim_seconds, s.locomotion.settle);
  EXPECT_TRUE(early.finer_runs.empty());
  // what was measured up to the stop is a part of what the whole run measured
  EXPECT_LE(early.max_rise, full.max_rise);
  EXPECT_LE(early.max_vertical_speed, full.max_vertical_speed);
  EXPECT_LE(early.max_depth, full.max_depth);
  EXPECT_LE(early.max_joint_excess, full.max_joint_excess);
  RecordProperty("full_sim_s", std::to_string(full.sim_seconds));
  RecordProperty("early_sim_s", std::to_string(early.sim_seconds));
  RecordProperty("reasons", full.reason + " | " + early.reason);
}

TEST(StopOnReject, AnAcceptedGaitIsTheSameBitForBit) {
  const WorldState g = chain_group(4);
  Scenario s;
  s.locomotion.eval_time = 5;
  s.locomotion.half_step_min = 0;  // its finer-step re-run too
  s.locomotion.step_checks = 1;
  const double limit = s.module.joint_limit - s.locomotion.angle_margin;
  const auto wave = travelling_wave(4, 0.35, 1.2, limit);
  const Evaluation a = evaluate_genes(s, g, Encoding::harmonic, wave);
  ASSERT_FALSE(a.rejected) << a.reason;
  ASSERT_EQ(a.finer_runs.size(), 1u);
  s.locomotion.stop_on_reject = true;
  const Evaluation b = evaluate_genes(s, g, Encoding::harmonic, wave);
  EXPECT_FALSE(b.rejected) << b.reason;
  EXPECT_FALSE(b.stopped_early);
  EXPECT_EQ(a.distance, b.distance);
  EXPECT_EQ(a.fitness, b.fitness);
  EXPECT_EQ(a.sim_seconds, b.sim_seconds);
  EXPECT_EQ(a.max_rise, b.max_rise);
  ASSERT_EQ(b.finer_runs.size(), 1u);
  EXPECT_EQ(a.finer_runs[0].distance, b.finer_runs[0].distance);
}

TEST(StopOnReject, QuietAtItsDefault) {
  Scenario s;
  EXPECT_EQ(dump_toml(s).find("stop_on_reject"), std::string::npos);
  s.locomotion.stop_on_reject = true;
  EXPECT_NE(dump_toml(s).find("stop_on_reject = true"), std::string::npos);
  Scenario t;
  apply_toml(t, "[locomotion]\nstop_on_reject = true\n", "test");
  EXPECT_TRUE(t.locomotion.stop_on_reject);
}
