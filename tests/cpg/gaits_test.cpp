// The quadruped experiment of the seed's §3.5: targets, refused scenarios, reproducibility, the CLI.
#include "modloco/cpg/gaits.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "modloco/config.hpp"
#include "modloco/files.hpp"
#include "modloco/rng.hpp"

using namespace modloco;
using namespace modloco::cpg;

namespace {

// a short version of the experiment: the same procedure, fewer and shorter runs
Scenario small() {
  Scenario s;
  s.gaits.trials = 1;
  s.gaits.drift_time = 2;
  s.gaits.demo_segment = 3;
  s.gaits.settle = 1;
  s.gaits.start_attempts = 2;
  s.gaits.start_time = 60;
  s.gaits.max_time = 20;
  return s;
}

std::string key_of_refusal(const Scenario& s) {
  try {
    validate_gaits(s);
  } catch (const ConfigError& e) {
    return e.key();
  }
  return "(accepted)";
}

}  // namespace

TEST(Gaits, TargetsAreTable31aWithTheLoopClosed) {
  const GaitsParams g;
  const auto walk = gait_targets(g, 0), trot = gait_targets(g, 1), bound = gait_targets(g, 2);
  EXPECT_EQ(walk, (std::array<double, 4>{0.75, 0.75, 0.5, 0.5}));
  EXPECT_EQ(trot, (std::array<double, 4>{0.5, 0.5, 0.5, 0.5}));
  EXPECT_EQ(bound, (std::array<double, 4>{0.5, 0.5, 0.0, 0.0}));
  // theta_1 - theta_2 + theta_2 - theta_3 + theta_3 - theta_4 - (theta_1 - theta_4) = 0 around the loop
  for (int gait = 0; gait < kGaitCount; ++gait) {
    const auto t = gait_targets(g, gait);
    EXPECT_NEAR(wrap_cycles(t[0] + t[3] - t[1] - t[2]), 0, 1e-15) << gait_name(gait);
  }
  EXPECT_EQ(quadruped_links()[1], (std::array<int, 2>{3, 2}));
}

TEST(Gaits, ScenariosTheExperimentCannotRunAreRefusedNamingTheKey) {
  Scenario s;
  EXPECT_EQ(key_of_refusal(s), "(accepted)");
  s.cpg.epoch = 1.5;  // longer than the 1 s period
  EXPECT_EQ(key_of_refusal(s), "cpg.epoch");
  s = {};
  s.cpg.link_type = "d";
  EXPECT_EQ(key_of_refusal(s), "cpg.link_type");
  s = {};
  s.cpg.interval = 0.0005;
  EXPECT_EQ(key_of_refusal(s), "cpg.interval");
  s = {};
  s.gaits.frequency = 100;
  EXPECT_EQ(key_of_refusal(s), "cpg.epoch");  // period 10 ms, epoch 100 ms
  // ranges of the parameter table
  Scenario t;
  EXPECT_THROW(set_param(t, "cpg.eta", "-0.001", "--set"), ConfigError);
  EXPECT_THROW(set_param(t, "gaits.amplitude_deg", "0", "--set"), ConfigError);
  EXPECT_THROW(set_param(t, "gaits.frequency", "-1", "--set"), ConfigError);
  EXPECT_THROW(set_param(t, "cpg.momentum", "1", "--set"), ConfigError);
  try {
    set_param(t, "cpg.eta", "-1", "--set");
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "cpg.eta");
  }
}

TEST(Gaits, StartsOnTheLimitCycleWithZeroWeights) {
  const Scenario s;
  const Network n = make_quadruped(s, 2, {0, 1, 2, 3}, main_algorithm(s));
  ASSERT_EQ(n.size(), 4u);
  ASSERT_EQ(n.link_count(), 4u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(n.amplitude(i) * 180 / kPi, 15, 1e-12);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(n.link(k).a_ij, 0);
    EXPECT_EQ(n.link(k).type, LinkType::tied);
    EXPECT_EQ(n.link(k).target, gait_targets(s.gaits, 2)[k]);
  }
  EXPECT_NEAR(n.phase_difference(0, 1), -0.5 / kPi, 1e-12);  // angles 0 and 1 rad
}

TEST(Gaits, SummaryIgnoresOtherTransitionsAndFailures) {
  std::vector<TrialResult> t(4);
  t[0] = {0, 1, 0, 1, false, false, true, 0, 0, 2.0};
  t[1] = {0, 1, 1, 1, false, false, true, 0, 0, 4.0};
  t[2] = {0, 1, 2, 1, false, false, false, 0, 0, 0};
  t[3] = {1, 0, 0, 1, false, false, true, 0, 0, 9.0};
  const TransitionStats st = summarise(t, 0, 1);
  EXPECT_EQ(st.trials, 3);
  EXPECT_EQ(st.converged, 2);
  EXPECT_DOUBLE_EQ(st.mean_s, 3.0);
  EXPECT_DOUBLE_EQ(st.sd_s, std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(st.median_s, 3.0);
  EXPECT_TRUE(std::isnan(summarise(t, 2, 0).mean_s));
}

// the whole experiment, small: the same JSON whatever the number of threads, and the documented shape
TEST(Gaits, ResultsAreIdenticalWithOneOrTwoThreads) {
  const Scenario s = small();
  const std::string one = gaits_json(s, run_gaits(s, 1));
  const std::string two = gaits_json(s, run_gaits(s, 2));
  EXPECT_EQ(fnv1a(one), fnv1a(two));
  const auto j = nlohmann::json::parse(one);
  EXPECT_EQ(j["gaits"], nlohmann::json({"walk", "trot", "bound"}));
  for (const char* key : {"mean_s", "sd_s", "converged", "seed_table_s"}) {
    ASSERT_EQ(j[key].size(), 3u) << key;
    for (int r = 0; r < 3; ++r) {
      ASSERT_EQ(j[key][r].size(), 3u) << key;
      EXPECT_TRUE(j[key][r][r].is_null()) << key;
    }
  }
  EXPECT_EQ(j["trials"].size(), 6u);
  EXPECT_EQ(j["improved"]["trials"].size(), 6u);
  EXPECT_DOUBLE_EQ(j["seed_table_s"][0][2].get<double>(), 4.6);
  for (const auto& row : j["converged"])
    for (const auto& c : row)
      if (!c.is_null()) EXPECT_TRUE(c.get<double>() >= 0 && c.get<double>() <= 1);
  // a different seed is a different experiment
  Scenario t = s;
  t.gaits.seed = 2;
  EXPECT_NE(fnv1a(gaits_json(t, run_gaits(t, 2))), fnv1a(one));
}

TEST(Gaits, CommandWritesTheResultsAndRefusesBadInput) {
  const auto dir = std::filesystem::temp_directory_path() / ("modloco_gaits_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  const std::string cli = MODLOCO_CLI;
  const std::string common =
      " gaits --trials 1 --seed 3 --no-plot --set gaits.drift_time=1 --set gaits.demo_segment=2"
      " --set gaits.settle=0.5 --set gaits.improved_control=0 >/dev/null 2>&1";
  EXPECT_EQ(std::system((cli + common + " --out " + dir.string()).c_str()), 0);
  const auto j = nlohmann::json::parse(read_file(dir / "transitions.json"));
  EXPECT_EQ(j["trials"].size(), 6u);
  EXPECT_TRUE(j["improved"].is_null());
  EXPECT_EQ(j["seed"], 3);
  for (const char* f : {"demo_bound-trot.csv", "demo_walk-bound.csv", "demo_trot-walk.csv", "drift.csv"})
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  const int bad = std::system((cli + common + " --set cpg.epoch=2 --out " + dir.string()).c_str());
  EXPECT_TRUE(WIFEXITED(bad));
  EXPECT_EQ(WEXITSTATUS(bad), 2);
  std::filesystem::remove_all(dir);
}
