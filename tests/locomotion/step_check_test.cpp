// The step-dependence check of the honest fitness (docs/locomotion.md, "Honest fitness"), on two real gaits that
// optimisers found for data/groups/chain4.json (data/gaits/README.md): a harmonic gait whose 1 ms distance is a
// property of the step, and a network gait that keeps its distance at every finer step.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "modloco/locomotion.hpp"
#include "modloco/optim/gait_problem.hpp"

using namespace modloco;

namespace {
const std::string kData = std::string(MODLOCO_SOURCE_DIR) + "/data/";

struct SavedGait {
  Encoding encoding;
  std::vector<double> genes;
  double fitness;  // what the optimiser logged
};

SavedGait load_gait(const std::string& name) {
  std::ifstream in(kData + "gaits/" + name);
  const auto j = nlohmann::json::parse(in);
  return {parse_encoding(j.at("meta").at("encoding").get<std::string>()), j.at("genes").get<std::vector<double>>(),
          j.at("fitness").get<double>()};
}

double change(double finer, double full) { return std::abs(finer - full) / full; }
}  // namespace

// random search, seed 3, found 0.833 m at 1 ms; 0.777 m at 0.5 ms passes the half-step check (-7 %), but at 0.25 ms
// the gait covers 0.388 m: only the quarter-step re-run exposes it
TEST(StepCheck, AGaitThatOnlyTheQuarterStepExposesIsRejected) {
  const Scenario s;
  ASSERT_EQ(s.locomotion.step_checks, 2);
  const WorldState group = optim::load_gait_group(kData + "groups/chain4.json", s);
  const SavedGait g = load_gait("chain4-step-artifact.json");
  const Evaluation ev = evaluate_genes(s, group, g.encoding, g.genes);
  EXPECT_DOUBLE_EQ(ev.distance, g.fitness);
  ASSERT_EQ(ev.finer_runs.size(), 2u) << ev.reason;
  EXPECT_LE(change(ev.finer_runs[0].distance, ev.distance), s.locomotion.half_step_tolerance)
      << "the half step alone would have passed it";
  EXPECT_GT(change(ev.finer_runs[1].distance, ev.distance), s.locomotion.half_step_tolerance);
  EXPECT_DOUBLE_EQ(ev.finer_runs[1].step, s.world.step / 4);
  EXPECT_TRUE(ev.rejected);
  EXPECT_EQ(ev.fitness, 0);
  EXPECT_EQ(ev.reason.rfind("step-dependent", 0), 0u) << ev.reason;
  EXPECT_NE(ev.reason.find("0.00025"), std::string::npos) << ev.reason;
  RecordProperty("reason", ev.reason);
}

// the GA, seed 3: a network gait of 1.03 m in 20 s that every check accepts, within 2 % at half and quarter step
TEST(StepCheck, AnHonestOneMetreGaitKeepsItsDistanceAtEveryFinerStep) {
  const Scenario s;
  const WorldState group = optim::load_gait_group(kData + "groups/chain4.json", s);
  const SavedGait g = load_gait("chain4-network-1m.json");
  const Evaluation ev = evaluate_genes(s, group, g.encoding, g.genes);
  EXPECT_FALSE(ev.rejected) << ev.reason;
  EXPECT_DOUBLE_EQ(ev.fitness, g.fitness);
  EXPECT_GT(ev.distance, 1.0);
  ASSERT_EQ(ev.finer_runs.size(), 2u);
  for (const auto& r : ev.finer_runs) EXPECT_LT(change(r.distance, ev.distance), 0.05) << r.distance;
}

// locomotion.finer_springs = "same": the re-runs keep the full step's springs, and the two shipped gaits keep their
// verdicts (docs/locomotion.md, "Which physics a finer step keeps"): the artifact is rejected at a quarter of the
// step, the network gait accepted (-0.6 % and -10 % at the two finer steps). The re-runs' distances differ from "stiffer"'s,
// so the springs did change
TEST(StepCheck, WithTheSameSpringsAtFinerStepsTheShippedGaitsKeepTheirVerdicts) {
  Scenario s;
  s.locomotion.finer_springs = "same";
  const WorldState group = optim::load_gait_group(kData + "groups/chain4.json", s);
  const SavedGait artifact = load_gait("chain4-step-artifact.json");
  const Evaluation a = evaluate_genes(s, group, artifact.encoding, artifact.genes);
  EXPECT_DOUBLE_EQ(a.distance, artifact.fitness);  // the full-step run is not touched
  EXPECT_TRUE(a.rejected);
  EXPECT_EQ(a.reason.rfind("step-dependent", 0), 0u) << a.reason;
  ASSERT_EQ(a.finer_runs.size(), 2u) << a.reason;
  EXPECT_GT(change(a.finer_runs[1].distance, a.distance), s.locomotion.half_step_tolerance);

  const SavedGait network = load_gait("chain4-network-1m.json");
  const Evaluation n = evaluate_genes(s, group, network.encoding, network.genes);
  EXPECT_FALSE(n.rejected) << n.reason;
  EXPECT_DOUBLE_EQ(n.fitness, network.fitness);
  ASSERT_EQ(n.finer_runs.size(), 2u);
  for (const auto& r : n.finer_runs) EXPECT_LT(change(r.distance, n.distance), 0.15) << r.distance;
  Scenario stiffer = s;
  stiffer.locomotion.finer_springs = "stiffer";
  const Evaluation ns = evaluate_genes(stiffer, group, network.encoding, network.genes);
  ASSERT_EQ(ns.finer_runs.size(), 2u);
  EXPECT_NE(ns.finer_runs[0].distance, n.finer_runs[0].distance);
}

// the number of re-runs is a parameter: 0 turns the check off, and every re-run's simulated time is counted
TEST(StepCheck, TheNumberOfFinerRunsFollowsTheParameterAndTheirTimeIsCounted) {
  Scenario s;
  s.locomotion.step_checks = 0;
  const WorldState group = optim::load_gait_group(kData + "groups/chain4.json", s);
  const SavedGait g = load_gait("chain4-step-artifact.json");
  const Evaluation off = evaluate_genes(s, group, g.encoding, g.genes);
  EXPECT_FALSE(off.rejected) << off.reason;
  EXPECT_TRUE(off.finer_runs.empty());
  s.locomotion.step_checks = 1;
  const Evaluation half = evaluate_genes(s, group, g.encoding, g.genes);
  EXPECT_FALSE(half.rejected) << half.reason;
  ASSERT_EQ(half.finer_runs.size(), 1u);
  EXPECT_DOUBLE_EQ(half.sim_seconds, 2 * off.sim_seconds);
}

// the label progress.png puts on its y axis: the fitness is a distance, in metres, over eval_time
TEST(StepCheck, TheGaitProblemNamesItsFitnessAndUnit) {
  Scenario s;
  s.locomotion.eval_time = 12.5;
  const WorldState group = optim::load_gait_group(kData + "groups/chain4.json", s);
  EXPECT_EQ(optim::gait_problem(s, group, Encoding::harmonic).fitness_label,
            "fitness: distance covered in 12.5 s (m)");
}
