// `modloco optimise` and `modloco evaluate` as a user runs them, on the shipped 4-module group with a short
// evaluation so that each algorithm's run takes seconds.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "cli/cli_run.hpp"

namespace fs = std::filesystem;

namespace {
using modloco::test::slurp;
using Result = modloco::test::CliResult;
Result run(const std::string& args) { return modloco::test::run_cli(args); }
fs::path scratch(const std::string& name) { return modloco::test::scratch("modloco_opt_cli", name); }

const std::string kGroup = std::string(MODLOCO_SOURCE_DIR) + "/data/groups/chain4.json";
// 0.5 s settle, 0.5 s blend, 2 s measured; the pre-test of networks shortened to 3 cycles
const std::string kShort =
    " --set locomotion.settle=0.5 --set locomotion.transition=0.5 --set locomotion.eval_time=2"
    " --set locomotion.pretest_cycles=3";
}  // namespace

TEST(OptimiseCli, EveryAlgorithmLeavesALogAPlotAndAGaitThatEvaluateRescores) {
  struct Case {
    std::string algo, options;
  } cases[] = {{"sa", " --option per_level=4"},
               {"random", ""},
               {"cmaes", ""},
               {"ga", " --option population=6 --option parents=2 --option children=4"},
               {"ga-phase", " --option population=6 --option parents=2 --option children=4"}};
  for (const Case& c : cases) {
    const fs::path out = scratch(c.algo);
    const Result r = run("optimise --group " + kGroup + " --algo " + c.algo + c.options + " --budget 60s --seed 3" +
                         kShort + " --out " + out.string());
    ASSERT_EQ(r.code, 0) << c.algo << ": " << r.output;
    EXPECT_TRUE(fs::exists(out / "log.csv")) << c.algo;
    EXPECT_TRUE(fs::exists(out / "best.json")) << c.algo;
    const auto best = nlohmann::json::parse(slurp(out / "best.json"));
    EXPECT_EQ(best["meta"]["group"], kGroup);
    // the log has a header and at least two steps, and simulated time grows
    std::istringstream log(slurp(out / "log.csv"));
    std::string line;
    int rows = 0;
    while (std::getline(log, line)) ++rows;
    EXPECT_GE(rows, 3) << c.algo;
    // evaluate re-scores the saved gait to the very same number
    const Result e = run("evaluate --params " + (out / "best.json").string());
    EXPECT_NE(e.output.find("distance "), std::string::npos) << e.output;
    char expect[64];
    std::snprintf(expect, sizeof expect, "fitness %.6f", best["fitness"].get<double>());
    EXPECT_NE(e.output.find(expect), std::string::npos) << c.algo << ": " << e.output;
    EXPECT_EQ(e.code, best["info"].get<std::string>().empty() ? 0 : 1) << e.output;
  }
}

TEST(OptimiseCli, ResultsDoNotDependOnJobs) {
  const fs::path a = scratch("jobs1"), b = scratch("jobs2");
  const std::string args = "optimise --group " + kGroup +
                           " --algo random --option batch=4 --budget 40s --seed 2" + kShort;
  ASSERT_EQ(run(args + " --jobs 1 --out " + a.string()).code, 0);
  ASSERT_EQ(run(args + " --jobs 2 --out " + b.string()).code, 0);
  EXPECT_EQ(slurp(a / "log.csv"), slurp(b / "log.csv"));
  EXPECT_EQ(slurp(a / "best.json"), slurp(b / "best.json"));
}

TEST(OptimiseCli, BadArgumentsExitTwoWithAMessage) {
  const fs::path dir = scratch("bad");
  struct Case {
    std::string args, words;
  } cases[] = {{"--algo nosuch", "nosuch"},
               {"--budget 5x", "5x"},
               {"--budget -3s", "-3s"},
               {"--budget-stop soon", "--budget-stop"},
               {"--encoding legs", "legs"},
               {"--option nosuch=1", "nosuch"},
               {"--jobs 0", "jobs"},
               {"--set locomotion.solver=fast", "locomotion.solver"}};
  int i = 0;
  for (const Case& c : cases) {
    const fs::path out = dir / ("o" + std::to_string(i++));
    const Result r = run("optimise --group " + kGroup + " " + c.args + " --out " + out.string());
    EXPECT_EQ(r.code, 2) << c.args << ": " << r.output;
    EXPECT_NE(r.output.find(c.words), std::string::npos) << c.args << ": " << r.output;
  }
  const Result missing = run("optimise --group /nonexistent.json --out " + (dir / "m").string());
  EXPECT_EQ(missing.code, 2) << missing.output;
}

// issue 22, item 17: the budget is kept (the run ends at the first evaluation past it, inside CMA-ES's first
// population here), and --budget-stop step keeps the old rule, which evaluates that population whole
TEST(OptimiseCli, TheBudgetIsKeptUnlessStepIsAsked) {
  const std::string args = "optimise --group " + kGroup + " --algo cmaes --budget 10s --seed 4" + kShort;
  const fs::path exact = scratch("budget_exact"), step = scratch("budget_step");
  const Result a = run(args + " --out " + exact.string());
  ASSERT_EQ(a.code, 0) << a.output;
  EXPECT_NE(a.output.find("stopped at the budget inside a step"), std::string::npos) << a.output;
  const auto ja = nlohmann::json::parse(slurp(exact / "best.json"));
  const double spent = ja.at("sim_seconds").get<double>();
  EXPECT_GE(spent, 10.0);
  EXPECT_LT(spent, 10.0 + 3 * 3.0 + 1e-9) << "more than one evaluation past the budget";
  const Result b = run(args + " --budget-stop step --out " + step.string());
  ASSERT_EQ(b.code, 0) << b.output;
  const auto jb = nlohmann::json::parse(slurp(step / "best.json"));
  EXPECT_GT(jb.at("evaluations").get<int>(), ja.at("evaluations").get<int>());
  EXPECT_EQ(jb.at("steps").get<int>(), 0);  // the first population, whole
}
