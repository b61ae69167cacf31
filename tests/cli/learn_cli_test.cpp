// `modloco learn` as a user runs it: its files, a genome that `modloco evaluate` accepts, a resume after SIGINT, and
// bad input refused with exit code 2 and nothing written.
#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <filesystem>
#include <thread>
#include <nlohmann/json.hpp>

#include "cli/cli_run.hpp"

namespace fs = std::filesystem;

namespace {
using modloco::test::run_cli;
using modloco::test::slurp;
fs::path scratch(const std::string& name) { return modloco::test::scratch("modloco_learn_cli", name); }

const std::string kGroup = std::string(MODLOCO_SOURCE_DIR) + "/data/groups/chain4.json";
// 0.5 s settle and blends, 1 s windows; evaluate of the genomes then measures 2 s
const std::string kShort =
    " --set locomotion.settle=0.5 --set locomotion.transition=0.5 --set locomotion.eval_time=2 --window 1";
}  // namespace

TEST(LearnCli, WritesALogGenomesAndAPlotThatEvaluateAccepts) {
  const fs::path out = scratch("run");
  const auto r = run_cli("learn --group " + kGroup + " --time 8s --seed 2" + kShort + " --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* f : {"log.csv", "final.json", "checkpoint", "progress.gp"}) EXPECT_TRUE(fs::exists(out / f)) << f;
  const auto log = slurp(out / "log.csv");
  EXPECT_EQ(log.rfind("window,time_s,checks_s,probe,reward,best,", 0), 0u) << log;
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 6) << "a header and five windows:\n" << log;
  const auto final_genome = nlohmann::json::parse(slurp(out / "final.json"));
  EXPECT_EQ(final_genome["meta"]["encoding"], "harmonic");
  EXPECT_EQ(final_genome["genes"].size(), 24u);
  // evaluate re-scores the genome off-line in the scenario it was learned in (exit 0 accepted, 1 rejected)
  const auto e = run_cli("evaluate --params " + (out / "final.json").string());
  EXPECT_TRUE(e.code == 0 || e.code == 1) << e.output;
  EXPECT_NE(e.output.find("distance "), std::string::npos) << e.output;
  // the same command again refuses the folder: it holds a checkpoint
  const auto again = run_cli("learn --group " + kGroup + " --time 8s --seed 2" + kShort + " --out " + out.string());
  EXPECT_EQ(again.code, 2) << again.output;
  // a longer budget resumes from it
  const auto more =
      run_cli("learn --group " + kGroup + " --time 11s --seed 2" + kShort + " --out " + out.string() + " --resume");
  EXPECT_EQ(more.code, 0) << more.output;
  EXPECT_NE(more.output.find("(resumed)"), std::string::npos) << more.output;
}

TEST(LearnCli, BadInputIsRefusedWithCode2AndNothingWritten) {
  const std::string base = "learn --group " + kGroup + " --time 8s" + kShort;
  struct Case {
    std::string args, names;
  } cases[] = {{" --method powell", "--method"},
               {" --window 0", "--window"},
               {" --verify sometimes", "--verify"},
               {" --sigma 1.5", "--sigma"},
               {" --max-step -1", "--max-step"},
               {" --time forever", "--time"},
               {" --set locomotion.transition=-1", "locomotion.transition"},
               {" --resume", "checkpoint"},
               {" --perturb wobble", "--perturb"},
               {" --perturb freeze:4", "--perturb"},
               {" --perturb heavy:1:0", "--perturb"},
               {" --perturb-at 5m", "--perturb-at"},
               {" --perturb slope --perturb-at never", "--perturb-at"},
               {" --set cpg.feedback_yaw=500", "cpg.feedback_yaw"}};
  for (const Case& c : cases) {
    const fs::path out = scratch("bad");
    const auto r = run_cli(base + c.args + " --out " + out.string());
    EXPECT_EQ(r.code, 2) << c.args << ": " << r.output;
    EXPECT_NE(r.output.find(c.names), std::string::npos) << c.args << ": " << r.output;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
  const fs::path out = scratch("nogroup");
  const auto r = run_cli("learn --group /nonexistent/group.json --out " + out.string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("/nonexistent/group.json"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST(LearnCli, AProcessKilledMidRunResumesToTheFilesOfAnUnbrokenRun) {
  // open loop, and closed loop with a frozen module from 1 s on (before or after the kill, wherever it lands)
  for (const std::vector<std::string>& extra :
       {std::vector<std::string>{}, std::vector<std::string>{"--set", "cpg.feedback_pitch=6", "--perturb", "freeze:1",
                                                             "--perturb-at", "1s"}}) {
    std::string args = " --group " + kGroup + " --time 15s --seed 4 --method random" + kShort;
    for (const std::string& a : extra) args += " " + a;
    const std::string tag = extra.empty() ? "" : "_perturbed";
    const fs::path whole = scratch("whole" + tag), cut = scratch("cut" + tag);
    ASSERT_EQ(run_cli("learn" + args + " --out " + whole.string()).code, 0);
    std::vector<std::string> argv{MODLOCO_CLI, "learn", "--group", kGroup, "--time", "15s", "--seed", "4", "--method",
                                  "random", "--set", "locomotion.settle=0.5", "--set", "locomotion.transition=0.5",
                                  "--set", "locomotion.eval_time=2", "--window", "1", "--out", cut.string()};
    argv.insert(argv.end(), extra.begin(), extra.end());
    const pid_t pid = modloco::test::spawn_logged(argv, cut.parent_path() / "cut.log");
    ASSERT_GT(pid, 0);
    // SIGKILL once the checkpoint of a window exists: anywhere in the next window, or while writing its files
    bool killed = false;
    for (int i = 0; i < 60000 && !killed; ++i) {
      if (fs::exists(cut / "checkpoint")) killed = ::kill(pid, SIGKILL) == 0;
      if (!killed) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  const int code = modloco::test::wait_exit_code(pid);
  ASSERT_TRUE(killed);
  ASSERT_EQ(code, 128 + SIGKILL) << "the run ended before the kill";
  const auto resumed = run_cli("learn" + args + " --out " + cut.string() + " --resume");
  ASSERT_EQ(resumed.code, 0) << resumed.output;
  for (const char* f : {"log.csv", "final.json", "checkpoint"})
    EXPECT_EQ(slurp(whole / f), slurp(cut / f)) << tag << " " << f;
  }
}
