// The command line's own checks, before any command runs: seeds, help, misspelt commands and options, refused
// runs that must leave no folder, and the group that evaluate finds through best.json (issue 22 items 7,
// 13-15).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "cli/cli_run.hpp"

namespace fs = std::filesystem;

namespace {
using modloco::test::slurp;
using Result = modloco::test::CliResult;
Result run(const std::string& args) {
  return modloco::test::run_cli(args);
}
fs::path scratch(const std::string& name) {
  return modloco::test::scratch("modloco_options_cli", name);
}

const std::string kGroup = std::string(MODLOCO_SOURCE_DIR) + "/data/groups/chain4.json";
const std::string kSeedMessage = "is not a seed (allowed: a whole number in [0, 9200000000000000000])";
}  // namespace

TEST(OptionsCli, EverySeedOptionRefusesNegativeAndOutOfRangeSeedsTheSameWay) {
  const std::string commands[] = {"optimise --group " + kGroup + " --budget 1s", "assemble --no-plot", "demo",
                                  "gaits"};
  const char* seeds[] = {
      "-1", "18446744073709551616", "18446744073709551615", "9200000000000000001", "1e3", "0x10", "' 7'"};
  int i = 0;
  for (const auto& c : commands)
    for (const char* seed : seeds) {
      const fs::path out = scratch("seed" + std::to_string(i++));
      const Result r = run(c + " --seed " + seed + " --out " + out.string());
      EXPECT_EQ(r.code, 2) << c << " --seed " << seed << ": " << r.output;
      EXPECT_EQ(r.output.find("modloco: --seed: "), 0u) << c << " --seed " << seed << ": " << r.output;
      EXPECT_NE(r.output.find(kSeedMessage), std::string::npos)
          << c << " --seed " << seed << ": " << r.output;
      EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1)
          << c << " --seed " << seed << ": " << r.output;
      EXPECT_FALSE(fs::exists(out)) << c << " --seed " << seed;
    }
  // the largest seed is taken
  const fs::path out = scratch("largest");
  const Result r =
      run("assemble --no-plot --modules 2 --time 0.05 --seed 9200000000000000000 --out " + out.string());
  EXPECT_EQ(r.code, 0) << r.output;
}

TEST(OptionsCli, RefusedRunsLeaveNoFolder) {
  const std::string optimise = "optimise --group " + kGroup + " --budget 1s ";
  const std::string refused[] = {optimise + "--algo nope",       optimise + "--jobs 0",
                                 optimise + "--option nosuch=1", optimise + "--modlues 3",
                                 "assemble --modlues 3",         "sweep --config nosuch.toml"};
  int i = 0;
  for (const auto& args : refused) {
    const fs::path out = scratch("refused" + std::to_string(i++));
    const Result r = run(args + " --out " + out.string());
    EXPECT_EQ(r.code, 2) << args << ": " << r.output;
    EXPECT_FALSE(fs::exists(out)) << args << " left " << out;
  }
}

TEST(OptionsCli, AFolderWhereAFileIsToBeWrittenIsBadInput) {
  const fs::path dir = scratch("folder");
  fs::create_directories(dir);
  const Result g = run("group --world " + std::string(MODLOCO_SOURCE_DIR) +
                       "/data/groups/chain8.json --path 4 --out " + dir.string());
  EXPECT_EQ(g.code, 2) << g.output;
  EXPECT_NE(g.output.find("--out: " + dir.string() + " is a folder"), std::string::npos) << g.output;
  const fs::path rec = scratch("recorded");
  ASSERT_EQ(run("assemble --no-plot --modules 2 --time 0.05 --record --out " + rec.string()).code, 0);
  const Result v = run("view " + rec.string() + " --out " + dir.string());
  EXPECT_EQ(v.code, 2) << v.output;
  EXPECT_NE(v.output.find("--out: " + dir.string() + " is a folder"), std::string::npos) << v.output;
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(OptionsCli, HelpNamesTheTypeOfEveryOption) {
  for (const char* c :
       {"demo", "assemble", "gaits", "group", "sweep", "optimise", "evaluate", "config", "view"}) {
    const Result r = run(std::string(c) + " --help");
    ASSERT_EQ(r.code, 0) << c << ": " << r.output;
    EXPECT_EQ(r.output.find(" TEXT"), std::string::npos) << c << ": " << r.output;
  }
  const Result a = run("assemble --help");
  for (const char* shown : {"--modules INT", "--time FLOAT", "--seed UINT", "--dmax FLOAT",
                            "--out DIR REQUIRED", "--config FILE", "--set KEY=VALUE"})
    EXPECT_NE(a.output.find(shown), std::string::npos) << shown << ": " << a.output;
  EXPECT_NE(run("optimise --help").output.find("--group FILE|NAME REQUIRED"), std::string::npos);
}

TEST(OptionsCli, AMisspeltOptionOrCommandGetsASuggestion) {
  const fs::path out = scratch("misspelt");
  const Result o = run("assemble --modlues 3 --out " + out.string());
  EXPECT_EQ(o.code, 2) << o.output;
  EXPECT_NE(
      o.output.find("; unknown option --modlues (did you mean --modules?); see 'modloco assemble --help'"),
      std::string::npos)
      << o.output;
  const Result eq = run("optimise --group " + kGroup + " --budegt=1s --out " + out.string());
  EXPECT_NE(eq.output.find("unknown option --budegt (did you mean --budget?)"), std::string::npos)
      << eq.output;
  const Result c = run("asemble --modules 3");
  EXPECT_EQ(c.code, 2) << c.output;
  EXPECT_NE(c.output.find("modloco: unknown command 'asemble' (did you mean 'assemble'?)"), std::string::npos)
      << c.output;
  const Result far = run("frobnicate");
  EXPECT_EQ(far.code, 2) << far.output;
  EXPECT_NE(far.output.find("unknown command 'frobnicate'; the commands are demo, assemble"),
            std::string::npos)
      << far.output;
  EXPECT_FALSE(fs::exists(out));
}

// the demo's best.json names "group.json", the file beside it: evaluate finds it from any folder (the test
// runs in the build tree, where there is no group.json)
TEST(OptionsCli, EvaluateFindsTheGroupBesideBestJson) {
  const fs::path dir = scratch("beside");
  fs::create_directories(dir);
  auto best =
      nlohmann::json::parse(slurp(std::string(MODLOCO_SOURCE_DIR) + "/data/gaits/chain4-network-1m.json"));
  best["meta"]["group"] = "group.json";
  modloco::test::write_text(dir / "best.json", best.dump(1));
  const std::string shorter =
      " --set locomotion.eval_time=0.25 --set locomotion.settle=0.25"
      " --set locomotion.transition=0.25 --set locomotion.pretest_cycles=3";
  const Result missing = run("evaluate --params " + (dir / "best.json").string() + shorter);
  EXPECT_EQ(missing.code, 2) << missing.output;
  EXPECT_NE(missing.output.find("meta.group: cannot read 'group.json': it is neither beside"),
            std::string::npos)
      << missing.output;
  EXPECT_NE(missing.output.find("pass --group FILE"), std::string::npos) << missing.output;
  fs::copy_file(kGroup, dir / "group.json");
  const Result r = run("evaluate --params " + (dir / "best.json").string() + shorter);
  EXPECT_LE(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("\nfitness "), std::string::npos) << r.output;
}
