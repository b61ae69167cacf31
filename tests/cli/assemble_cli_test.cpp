// `modloco assemble` as a user runs it: files written, byte-identical reruns, continuing from a world file, and
// bad input refused with exit code 2, a message naming the problem and no output folder.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "cli/cli_run.hpp"

namespace fs = std::filesystem;

namespace {
using modloco::test::slurp;
using Result = modloco::test::CliResult;
Result run(const std::string& args) { return modloco::test::run_cli(args); }
fs::path scratch(const std::string& name) { return modloco::test::scratch("modloco_cli_test", name); }
void write(const fs::path& p, const std::string& text) { modloco::test::write_text(p, text); }

const std::string kScene = "assemble --modules 6 --seed 5 --set world.arena_radius=0.2 --no-plot";
const std::string kSmall = kScene + " --time 3";
}  // namespace

TEST(AssembleCli, WritesTheFilesAndRerunsAreByteIdentical) {
  const fs::path a = scratch("a"), b = scratch("b");
  const Result ra = run(kSmall + " --out " + a.string());
  ASSERT_EQ(ra.code, 0) << ra.output;
  const Result rb = run(kSmall + " --out " + b.string());
  ASSERT_EQ(rb.code, 0) << rb.output;
  for (const char* f : {"world.json", "metrics.json", "metrics.csv"}) {
    ASSERT_TRUE(fs::exists(a / f)) << f;
    EXPECT_EQ(slurp(a / f), slurp(b / f)) << f << " differs between two identical runs";
  }
  const auto m = nlohmann::json::parse(slurp(a / "metrics.json"));
  for (const char* key : {"components", "mean_group_size", "mean_connections_per_module", "docks", "exploded",
                          "sim_time", "seed", "config_hash", "version"})
    EXPECT_TRUE(m.contains(key)) << key;
  EXPECT_EQ(m["seed"], 5);
  EXPECT_DOUBLE_EQ(m["sim_time"].get<double>(), 3.0);
  EXPECT_NE(ra.output.find("components"), std::string::npos) << "no human summary: " << ra.output;
}

TEST(AssembleCli, LoadContinuesTheRun) {
  const fs::path a = scratch("load_a"), b = scratch("load_b");
  ASSERT_EQ(run(kSmall + " --out " + a.string()).code, 0);
  const Result r = run(kScene + " --load " + (a / "world.json").string() + " --time 2 --out " + b.string());
  ASSERT_EQ(r.code, 0) << r.output;
  const auto m = nlohmann::json::parse(slurp(b / "metrics.json"));
  EXPECT_DOUBLE_EQ(m["sim_time"].get<double>(), 5.0);
  EXPECT_NE(slurp(a / "world.json"), slurp(b / "world.json"));
}

TEST(AssembleCli, TypoInConfigExitsTwoNamingTheKeyAndWritesNothing) {
  const fs::path dir = scratch("typo");
  write(dir / "in" / "bad.toml", "[dock]\nd_max_cm = 0.24\nl_maks_cm = 0.4\n");
  const fs::path out = dir / "out";
  const Result r = run("assemble --config " + (dir / "in" / "bad.toml").string() + " --out " + out.string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("dock.l_maks_cm"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("bad.toml:3"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("l_max_cm"), std::string::npos) << "no suggestion: " << r.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST(AssembleCli, BadFlagValuesAndWorldFilesExitTwoAndWriteNothing) {
  const fs::path dir = scratch("bad");
  write(dir / "in" / "truncated.json", "{\"format\": \"modloco-world\", \"version\": 1, \"modules\": [");
  struct Case {
    std::string args, words;
  } cases[] = {
      {"--modules -3", "assembly.modules"},
      {"--modules 1000000", "assembly.modules"},
      {"--dmax nan", "dock.d_max_cm"},
      {"--delta-max 7deg", "dock.delta_max_deg"},
      {"--set world.step=0", "world.step"},
      {"--set world.solver=fast", "world.solver"},
      {"--set nosuch.key=1", "nosuch.key"},
      {"--load " + (dir / "in" / "truncated.json").string(), "not valid JSON"},
      {"--load " + (dir / "in").string(), "directory"},
      {"--load " + (dir / "missing.json").string(), "missing.json"},
  };
  int i = 0;
  for (const Case& c : cases) {
    const fs::path out = dir / ("out" + std::to_string(i++));
    const Result r = run("assemble --time 1 " + c.args + " --out " + out.string());
    EXPECT_EQ(r.code, 2) << c.args << ": " << r.output;
    EXPECT_NE(r.output.find(c.words), std::string::npos) << c.args << ": " << r.output;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
}

TEST(AssembleCli, UnusableOutputFolderExitsTwo) {
  const fs::path dir = scratch("unusable");
  write(dir / "a_file", "keep me");
  for (const fs::path out : {dir / "a_file", dir / "a_file" / "below"}) {
    const Result r = run("assemble --modules 2 --time 0.1 --out " + out.string());
    EXPECT_EQ(r.code, 2) << out << ": " << r.output;
    EXPECT_NE(r.output.find(out.string()), std::string::npos) << r.output;
  }
  EXPECT_EQ(slurp(dir / "a_file"), "keep me");
}
