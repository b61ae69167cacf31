// locomotion.step_check_policy = "best" (docs/locomotion.md, "Which evaluations re-run at finer steps"): a gait
// whose full-step distance beats the best so far gets every finer-step re-run, exactly as evaluate_genes gives it;
// one that does not keeps its full-step distance without them.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "modloco/config.hpp"
#include "modloco/locomotion.hpp"
#include "modloco/optim/gait_problem.hpp"

using namespace modloco;

namespace {
const std::string kData = std::string(MODLOCO_SOURCE_DIR) + "/data/";

std::vector<double> fixture_genes() {
  std::ifstream in(kData + "gaits/chain4-step-artifact.json");
  return nlohmann::json::parse(in).at("genes").get<std::vector<double>>();
}

// short runs and one re-run at half the step, from any distance: cheap, and the check is due
Scenario short_runs() {
  Scenario s;
  s.locomotion.eval_time = 4;
  s.locomotion.step_checks = 1;
  s.locomotion.half_step_min = 0;
  return s;
}
}  // namespace

TEST(StepCheckPolicy, AGaitThatBeatsTheBestIsReCheckedAndOneThatDoesNotIsNot) {
  const Scenario s = short_runs();
  const WorldState group = optim::load_gait_group(kData + "groups/chain4.json", s);
  const std::vector<double> genes = fixture_genes();
  const Evaluation full = evaluate_genes(s, group, Encoding::harmonic, genes);
  ASSERT_EQ(full.finer_runs.size(), 1u) << full.reason;
  ASSERT_GT(full.distance, 0.0);

  // beating the best by the least amount there is: the re-run is done, and everything is evaluate_genes'
  const Evaluation above =
      evaluate_genes_for_best(s, group, Encoding::harmonic, genes, std::nextafter(full.distance, 0.0));
  EXPECT_FALSE(above.step_check_skipped);
  EXPECT_EQ(above.rejected, full.rejected);
  EXPECT_EQ(above.reason, full.reason);
  EXPECT_EQ(above.fitness, full.fitness);
  EXPECT_EQ(above.sim_seconds, full.sim_seconds);
  ASSERT_EQ(above.finer_runs.size(), 1u);
  EXPECT_EQ(above.finer_runs[0].distance, full.finer_runs[0].distance);

  // equal to the best does not beat it: no re-run, the full-step distance is the fitness, the cost that of one run
  const Evaluation tie = evaluate_genes_for_best(s, group, Encoding::harmonic, genes, full.distance);
  EXPECT_TRUE(tie.step_check_skipped);
  EXPECT_FALSE(tie.rejected) << tie.reason;
  EXPECT_TRUE(tie.finer_runs.empty());
  EXPECT_EQ(tie.distance, full.distance);
  EXPECT_EQ(tie.fitness, full.distance);
  const LocomotionParams& L = s.locomotion;
  EXPECT_NEAR(tie.sim_seconds, L.settle + L.transition + L.eval_time, 1e-9);
  EXPECT_LT(tie.sim_seconds, full.sim_seconds);
}

TEST(StepCheckPolicy, TheGaitProblemAsksForTheBestOnlyUnderThePolicy) {
  Scenario s;
  s.locomotion.eval_time = 0.5;
  const WorldState group = optim::load_gait_group(kData + "groups/chain4.json", s);
  EXPECT_FALSE(optim::gait_problem(s, group, Encoding::harmonic).fitness_given_best);
  s.locomotion.step_check_policy = "best";
  EXPECT_NO_THROW(validate(s));
  EXPECT_TRUE(optim::gait_problem(s, group, Encoding::harmonic).fitness_given_best);
  // at its default the key is not in the dump (so not in the config hash); away from it, it is
  EXPECT_NE(dump_toml(s).find("step_check_policy = \"best\""), std::string::npos);
  EXPECT_EQ(dump_toml(Scenario{}).find("step_check_policy"), std::string::npos);
  s.locomotion.step_check_policy = "sometimes";
  EXPECT_THROW(validate(s), ConfigError);
}
