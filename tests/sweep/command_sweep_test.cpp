// Sweeps of `optimise` and `gaits`: the presets run with one row per run carrying the command's metrics, the
// same outputs with --jobs 1 and 2, a cut results file resumed to the same outputs, a sweep run identical to
// the command run by hand with the run's seed, and the command's own keys checked before anything runs.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "cli/cli_run.hpp"
#include "sweep/sweep_outputs.hpp"
#include "modloco/config.hpp"
#include "modloco/sweep.hpp"

namespace fs = std::filesystem;
using modloco::test::run_cli;
using modloco::test::slurp;
using modloco::test::write_text;
using modloco::test::expect_same_outputs;
using modloco::test::lines_of;

namespace {

const std::string kData = std::string(MODLOCO_SOURCE_DIR) + "/data";
const std::string kOptimise = kData + "/sweeps/optimise-tiny.toml";
const std::string kGaits = kData + "/sweeps/gaits-tiny.toml";

fs::path scratch(const std::string& name) {
  return modloco::test::scratch("modloco_cmd_sweep_test", name);
}

// a preset's uninterrupted single-process sweep, made once per test process
const fs::path& reference(const std::string& preset, const std::string& name) {
  static std::map<std::string, fs::path> made;
  auto it = made.find(preset);
  if (it != made.end()) return it->second;
  const fs::path d = scratch(name);
  const auto r = run_cli("sweep --config " + preset + " --out " + d.string() + " --jobs 1");
  EXPECT_EQ(r.code, 0) << r.output;
  return made[preset] = d;
}

// the cut-line resume of sweep_cli_test, on another preset
void resume_after_a_cut_line(const std::string& preset, const fs::path& ref, const std::string& name) {
  const fs::path d = scratch(name);
  fs::copy(ref, d, fs::copy_options::recursive);
  fs::remove(d / "aggregate.csv");
  const auto lines = lines_of(slurp(d / "runs.jsonl"));
  ASSERT_GE(lines.size(), 3u);
  const std::size_t keep = lines.size() / 2;
  std::string cut;
  for (std::size_t i = 0; i < keep; ++i) cut += lines[i] + "\n";
  cut += lines[keep].substr(0, lines[keep].size() / 3);
  write_text(d / "runs.jsonl", cut);
  const auto r = run_cli("sweep --config " + preset + " --out " + d.string() + " --jobs 2");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("line " + std::to_string(keep + 1) + " dropped"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(std::to_string(keep) + " already recorded, " + std::to_string(lines.size() - keep) +
                          " to do"),
            std::string::npos)
      << r.output;
  const auto after = lines_of(slurp(d / "runs.jsonl"));
  ASSERT_EQ(after.size(), lines.size());
  for (std::size_t i = 0; i < keep; ++i) EXPECT_EQ(after[i], lines[i]);
  expect_same_outputs(ref, d);
}

}  // namespace

TEST(OptimiseSweep, PresetRecordsEveryRunWithItsMetricsAndAFigure) {
  const fs::path& d = reference(kOptimise, "optimise");
  const modloco::SweepDesign design = modloco::load_sweep(kOptimise);
  EXPECT_EQ(design.command, "optimise");
  ASSERT_EQ(design.runs(), 4u);
  const auto lines = lines_of(slurp(d / "runs.jsonl"));
  ASSERT_EQ(lines.size(), design.runs());
  std::set<std::uint64_t> seeds;
  for (const auto& l : lines) {
    const auto j = nlohmann::json::parse(l);
    const auto& res = j.at("result");
    for (const char* k : {"best_fitness", "evaluations", "sim_seconds", "rejected", "rejected_by", "best_genes"})
      EXPECT_TRUE(res.contains(k)) << k << " missing in " << l;
    EXPECT_GE(res.at("sim_seconds").get<double>(), 8.0) << "the budget is 8 s of simulated time";
    EXPECT_EQ(res.at("status"), "complete");
    EXPECT_EQ(res.at("seed").get<std::uint64_t>(), j.at("seed").get<std::uint64_t>());
    EXPECT_TRUE(j.at("params").contains("optimise.option.sigma"));
    seeds.insert(j.at("seed").get<std::uint64_t>());
  }
  EXPECT_EQ(seeds.size(), design.runs()) << "every run has its own optimiser seed";
  const auto csv = lines_of(slurp(d / "aggregate.csv"));
  ASSERT_EQ(csv.size(), design.settings() + 1);
  EXPECT_EQ(csv[0].rfind("setting,optimise.option.sigma,runs,best_fitness_mean,best_fitness_sd,", 0), 0u) << csv[0];
  EXPECT_TRUE(fs::exists(d / "fig.dat"));
  EXPECT_TRUE(fs::exists(d / "fig.gp"));
}

TEST(OptimiseSweep, ARunIsTheOptimisationTheCommandMakesWithThatSeed) {
  const fs::path& d = reference(kOptimise, "optimise");
  const auto first = nlohmann::json::parse(lines_of(slurp(d / "runs.jsonl")).at(0));
  const auto& res = first.at("result");
  const fs::path out = scratch("by-hand");
  const std::string sigma = first.at("params").at("optimise.option.sigma").get<std::string>();
  const auto r = run_cli("optimise --group " + kData + "/groups/chain4.json --algo random --budget 8s --option batch=2"
                         " --option sigma=" + sigma + " --seed " + std::to_string(first.at("seed").get<std::uint64_t>()) +
                         " --set locomotion.settle=0.5 --set locomotion.transition=0.5 --set locomotion.eval_time=1"
                         " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const auto best = nlohmann::json::parse(slurp(out / "best.json"));
  EXPECT_EQ(best.at("fitness").get<double>(), res.at("best_fitness").get<double>());
  EXPECT_EQ(best.at("evaluations"), res.at("evaluations"));
  EXPECT_EQ(best.at("genes"), res.at("best_genes"));
  EXPECT_EQ(best.at("sim_seconds").get<double>(), res.at("sim_seconds").get<double>());
}

TEST(OptimiseSweep, TwoJobsAndAResumeAfterACutLineGiveTheSameOutputs) {
  const fs::path& ref = reference(kOptimise, "optimise");
  const fs::path d = scratch("optimise-jobs2");
  const auto r = run_cli("sweep --config " + kOptimise + " --out " + d.string() + " --jobs 2");
  ASSERT_EQ(r.code, 0) << r.output;
  expect_same_outputs(ref, d);
  resume_after_a_cut_line(kOptimise, ref, "optimise-resume");
}

TEST(GaitsSweep, PresetRecordsTheTransitionMeasuresOfEveryRun) {
  const fs::path& d = reference(kGaits, "gaits");
  const modloco::SweepDesign design = modloco::load_sweep(kGaits);
  EXPECT_EQ(design.command, "gaits");
  const auto lines = lines_of(slurp(d / "runs.jsonl"));
  ASSERT_EQ(lines.size(), design.runs());
  for (const auto& l : lines) {
    const auto j = nlohmann::json::parse(l);
    const auto& res = j.at("result");
    for (const char* k : {"mean_s", "converged", "walk_trot_mean_s", "bound_walk_converged", "trials"})
      EXPECT_TRUE(res.contains(k)) << k << " missing in " << l;
    EXPECT_EQ(res.at("trials"), 6) << "one trial per ordered transition";
  }
  const auto csv = lines_of(slurp(d / "aggregate.csv"));
  ASSERT_EQ(csv.size(), design.settings() + 1);
  EXPECT_EQ(csv[0].rfind("setting,cpg.momentum,runs,mean_s_mean,mean_s_sd,mean_s_n,", 0), 0u) << csv[0];
  EXPECT_TRUE(fs::exists(d / "fig.dat"));
  // the run with the scenario's gaits.seed set by hand gives the same table
  const auto first = nlohmann::json::parse(lines.at(0));
  const fs::path out = scratch("gaits-by-hand");
  const auto r = run_cli("gaits --trials 1 --set gaits.drift_time=0 --set gaits.demo_segment=1 --set gaits.improved_gain=0"
                         " --set gaits.improved_control=0 --momentum " +
                         first.at("params").at("cpg.momentum").dump() + " --seed " +
                         std::to_string(first.at("seed").get<std::uint64_t>()) + " --no-plot --threads 1 --out " +
                         out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const auto t = nlohmann::json::parse(slurp(out / "transitions.json"));
  EXPECT_EQ(t.at("mean_s").at(0).at(1).dump(), first.at("result").at("walk_trot_mean_s").dump());
  EXPECT_EQ(t.at("converged").at(2).at(0).dump(), first.at("result").at("bound_walk_converged").dump());
}

TEST(GaitsSweep, TwoJobsAndAResumeAfterACutLineGiveTheSameOutputs) {
  const fs::path& ref = reference(kGaits, "gaits");
  const fs::path d = scratch("gaits-jobs2");
  const auto r = run_cli("sweep --config " + kGaits + " --out " + d.string() + " --jobs 2");
  ASSERT_EQ(r.code, 0) << r.output;
  expect_same_outputs(ref, d);
  resume_after_a_cut_line(kGaits, ref, "gaits-resume");
}

TEST(CommandSweep, TheCommandsOwnKeysAreCheckedBeforeAnythingRuns) {
  const std::string head = "[sweep]\ncommand = \"optimise\"\nseed = 1\nrepetitions = 1\n[base]\n";
  const std::string group = "optimise.group = \"" + kData + "/groups/chain4.json\"\n";
  struct Case {
    std::string doc, key, says;
  };
  const std::vector<Case> cases = {
      {head + "optimise.algo = \"sa\"\n", "optimise.group", "missing"},
      {head + group + "optimise.algo = \"nosuch\"\n", "optimise.algo", "unknown algorithm"},
      {head + group + "optimise.seed = 3\n", "optimise.seed", "derived from sweep.seed"},
      {head + group + "optimise.budget = \"5x\"\n", "optimise.budget", "5x"},
      {head + group + "optimise.colour = 1\n", "optimise.colour", "unknown key"},
      {head + group + "optimise.algo = \"random\"\n[vary]\noptimise.option.sigmaa = [0.1]\n", "optimise.option",
       "sigmaa"},
      {head + "optimise.group = \"no/such/group.json\"\n", "optimise.group", "no/such/group.json"},
      {head + group + "[vary]\noptimise.budget = [60, \"1m\"]\n", "optimise.budget", "listed twice"},
      {"[sweep]\ncommand = \"gaits\"\nrepetitions = 1\n[base]\ngaits.seed = 4\n", "gaits.seed", "derived"},
      {"[sweep]\ncommand = \"gaits\"\nrepetitions = 1\n[base]\noptimise.algo = \"sa\"\n", "optimise.algo",
       "unknown"},
  };
  for (const auto& c : cases) {
    try {
      modloco::parse_sweep(c.doc, "bad.toml");
      ADD_FAILURE() << "accepted:\n" << c.doc;
    } catch (const modloco::ConfigError& e) {
      EXPECT_EQ(e.key(), c.key) << e.what() << "\n" << c.doc;
      EXPECT_NE(std::string(e.what()).find(c.says), std::string::npos) << e.what();
    }
  }
  // budgets are one value however written; the same file twice is the same sweep
  const auto a = modloco::parse_sweep(head + group + "optimise.budget = \"1m\"\n", "a.toml");
  const auto b = modloco::parse_sweep(head + group + "optimise.budget = 60\n", "b.toml");
  EXPECT_EQ(a.fingerprint, b.fingerprint);
  EXPECT_EQ(a.command_base.at("optimise.budget"), "60");
  const auto c = modloco::parse_sweep(head + group + "optimise.budget = 61\n", "c.toml");
  EXPECT_NE(a.fingerprint, c.fingerprint);
  // the run's seed goes to the optimiser, not into the scenario
  const modloco::SweepRun r = modloco::sweep_run(a, 0);
  EXPECT_EQ(r.params.at("optimise.seed"), std::to_string(r.seed));
  EXPECT_EQ(r.params.at("optimise.group"), kData + "/groups/chain4.json");
}
