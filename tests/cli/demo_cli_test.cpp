// modloco demo end to end on a tiny scene: six modules in a small arena with lenient docking (so a group
// forms within seconds), short gait evaluations and a budget of two annealing levels. Checks every file, that
// the summary agrees with best.json and with modloco evaluate, the two trajectory segments, byte-identical
// reruns, a SIGKILL in the middle of the optimisation followed by a rerun, and refused options.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <thread>

#include "cli/cli_run.hpp"
#include "modloco/trajectory.hpp"

namespace modloco {
namespace {

using nlohmann::json;
using test::run_cli;
using test::scratch;
using test::slurp;
namespace fs = std::filesystem;

// seed 2 docks three of the six modules into a chain within 4 s (the browser test's scene)
const std::string kTiny =
    "--modules 6 --time 4 --seed 2 --budget 40s --jobs 2 --set world.arena_radius=0.15 "
    "--set assembly.min_spacing=0.07 --set dock.d_max_cm=0.5 --set dock.l_max_cm=0.8 "
    "--set dock.delta_max_deg=15 --set locomotion.settle=0.2 --set locomotion.transition=0.3 "
    "--set locomotion.eval_time=1";

// every file whose bytes must not depend on the run (timing.json holds wall and CPU times)
const char* const kResults[] = {"demo.json", "world.json", "metrics.json",   "metrics.csv", "group.json",
                                "log.csv",   "best.json",  "trajectory.mlt", "replay.html", "summary.json"};

class DemoCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(scratch("demo_cli", "a"));
    const auto r = run_cli("demo " + kTiny + " --out " + dir_->string());
    code_ = r.code;
    output_ = new std::string(r.output);
  }
  static void TearDownTestSuite() {
    fs::remove_all(dir_->parent_path());
    delete dir_;
    delete output_;
  }
  void SetUp() override { ASSERT_EQ(code_, 0) << *output_; }
  static json read(const std::string& name) { return json::parse(slurp(*dir_ / name)); }

  static fs::path* dir_;
  static std::string* output_;
  static int code_;
};
fs::path* DemoCli::dir_ = nullptr;
std::string* DemoCli::output_ = nullptr;
int DemoCli::code_ = -1;

// `modloco demo ARGS --out dir`, killed with SIGKILL as soon as its first checkpoint exists
void kill_at_first_checkpoint(const std::string& args, const fs::path& c) {
  std::vector<std::string> argv = {MODLOCO_CLI, "demo"};
  std::istringstream words(args);
  for (std::string w; words >> w;) argv.push_back(w);
  argv.push_back("--out");
  argv.push_back(c.string());
  const pid_t pid = test::spawn_logged(argv, c.parent_path() / "c.log");
  ASSERT_GT(pid, 0);
  bool killed = false;
  for (int i = 0; i < 6000 && !killed; ++i) {
    if (fs::exists(c / "checkpoint")) {
      killed = ::kill(pid, SIGKILL) == 0;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  const int code = test::wait_exit_code(pid);
  ASSERT_TRUE(killed) << slurp(c.parent_path() / "c.log");
  ASSERT_EQ(code, 128 + SIGKILL) << "the run ended before the kill: " << slurp(c.parent_path() / "c.log");
}

TEST_F(DemoCli, WritesEveryFileAndNamesItsStages) {
  for (const char* f : {"demo.json", "world.json", "metrics.json", "metrics.csv", "metrics.png",
                        "metrics.svg", "group.json", "log.csv", "best.json", "checkpoint", "progress.png",
                        "progress.svg", "trajectory.mlt", "replay.html", "summary.json", "timing.json"}) {
    EXPECT_TRUE(fs::exists(*dir_ / f)) << f;
    EXPECT_GT(fs::file_size(*dir_ / f), 0u) << f;
  }
  const json s = read("summary.json");
  std::vector<std::string> listed = s.at("files").get<std::vector<std::string>>();
  for (const char* f : {"world.json", "best.json", "trajectory.mlt", "replay.html", "metrics.png",
                        "progress.svg", "summary.json"})
    EXPECT_NE(std::find(listed.begin(), listed.end(), f), listed.end()) << f;
  for (const char* stage : {"[1/4] assemble", "[2/4] group", "[3/4] optimise", "[4/4] replay"})
    EXPECT_NE(output_->find(stage), std::string::npos) << stage << "\n" << *output_;
  const json t = read("timing.json");
  for (const char* stage : {"assemble", "group", "optimise", "replay"}) {
    EXPECT_GE(t.at("stages").at(stage).at("cpu_seconds").get<double>(), 0) << stage;
    EXPECT_GE(t.at("stages").at(stage).at("wall_seconds").get<double>(), 0) << stage;
  }
}

TEST_F(DemoCli, SummaryAgreesWithBestJsonAndWithEvaluate) {
  const json s = read("summary.json"), b = read("best.json"), m = read("metrics.json");
  EXPECT_EQ(s.at("status"), "complete");
  EXPECT_EQ(s.at("seed"), 2);
  EXPECT_EQ(s.at("config_hash"), m.at("config_hash"));
  EXPECT_EQ(s.at("assembly").at("docks"), m.at("docks"));
  EXPECT_EQ(s.at("group").at("status"), "ok");
  const auto modules = s.at("group").at("modules").get<std::vector<int>>();
  EXPECT_GE(modules.size(), 2u);
  EXPECT_EQ(static_cast<int>(modules.size()), m.at("largest_group").get<int>());
  EXPECT_EQ(s.at("optimisation").at("algo"), "sa");
  EXPECT_EQ(s.at("optimisation").at("budget_seconds").get<double>(), 40);
  EXPECT_EQ(s.at("optimisation").at("evaluations"), b.at("evaluations"));
  EXPECT_EQ(s.at("optimisation").at("status"), "complete");
  EXPECT_GE(b.at("sim_seconds").get<double>(), 40);
  EXPECT_EQ(s.at("best_gait").at("fitness").get<double>(), b.at("fitness").get<double>());
  EXPECT_TRUE(s.at("best_gait").at("recorded_run_equals_best_json").get<bool>());
  EXPECT_EQ(b.at("meta").at("assembly_modules").get<std::vector<int>>(), modules);

  const auto ev = run_cli("evaluate --params " + (*dir_ / "best.json").string() + " --group " +
                          (*dir_ / "group.json").string());
  ASSERT_TRUE(ev.code == 0 || ev.code == 1) << ev.output;
  const auto at = ev.output.find("distance ");
  ASSERT_NE(at, std::string::npos) << ev.output;
  EXPECT_NEAR(std::stod(ev.output.substr(at + 9)), s.at("best_gait").at("distance").get<double>(), 1e-6)
      << ev.output;
  EXPECT_EQ(ev.code == 0, s.at("best_gait").at("accepted").get<bool>()) << ev.output;
}

TEST_F(DemoCli, TrajectoryHoldsTheAssemblyThenTheGait) {
  const Trajectory t = decode_trajectory(slurp(*dir_ / "trajectory.mlt"));
  ASSERT_EQ(t.segments.size(), 2u);
  EXPECT_EQ(t.segments[0].name, "assembly");
  EXPECT_EQ(t.segments[0].modules.size(), 6u);
  EXPECT_FALSE(t.segments[0].events.empty());
  const auto& gait = t.segments[1];
  EXPECT_EQ(gait.name, "learned gait");
  const json s = read("summary.json");
  const auto modules = s.at("group").at("modules").get<std::vector<int>>();
  ASSERT_EQ(gait.modules.size(), modules.size());
  for (std::size_t i = 0; i < modules.size(); ++i) {
    EXPECT_EQ(gait.modules[i].id, modules[i]);
    EXPECT_FALSE(gait.modules[i].legs);
  }
  // settle + transition + evaluation, 1.5 s of the group moving
  EXPECT_NEAR(gait.times.back() - gait.times.front(), 1.5, 1e-9);
  EXPECT_EQ(s.at("trajectory").at("segments").size(), 2u);
  EXPECT_EQ(s.at("trajectory").at("bytes").get<std::size_t>(), fs::file_size(*dir_ / "trajectory.mlt"));
}

TEST_F(DemoCli, SameSeedGivesTheSameBytesAndAKilledRunResumesToThem) {
  // uninterrupted, once more
  const fs::path b = scratch("demo_cli", "b");
  const auto rb = run_cli("demo " + kTiny + " --out " + b.string());
  ASSERT_EQ(rb.code, 0) << rb.output;
  for (const char* f : kResults) EXPECT_EQ(slurp(*dir_ / f), slurp(b / f)) << f;

  // killed once the optimisation has written its first checkpoint, then the same command again
  const fs::path c = scratch("demo_cli", "c");
  ASSERT_NO_FATAL_FAILURE(kill_at_first_checkpoint(kTiny, c));
  EXPECT_FALSE(fs::exists(c / "summary.json"));
  const auto rc = run_cli("demo " + kTiny + " --out " + c.string());
  ASSERT_EQ(rc.code, 0) << rc.output;
  EXPECT_NE(rc.output.find("continuing"), std::string::npos) << rc.output;
  EXPECT_NE(rc.output.find("assemble: reused"), std::string::npos) << rc.output;
  EXPECT_NE(rc.output.find("resumed from its checkpoint"), std::string::npos) << rc.output;
  for (const char* f : kResults) EXPECT_EQ(slurp(*dir_ / f), slurp(c / f)) << f;

  // a finished demo: the same command does nothing, --resume too
  const auto again = run_cli("demo " + kTiny + " --resume --out " + c.string());
  EXPECT_EQ(again.code, 0) << again.output;
  EXPECT_NE(again.output.find("complete"), std::string::npos) << again.output;
}

// --learn online: the scene of kTiny, the learning stage `modloco learn` (windows of 0.5 s after 0.3 s blends) for
// 5 simulated seconds, its finer-step re-runs counted
const std::string kTinyOnline =
    "--modules 6 --time 4 --seed 2 --learn online --budget 5s --window 0.5 --set world.arena_radius=0.15 "
    "--set assembly.min_spacing=0.07 --set dock.d_max_cm=0.5 --set dock.l_max_cm=0.8 "
    "--set dock.delta_max_deg=15 --set locomotion.settle=0.2 --set locomotion.transition=0.3 "
    "--set locomotion.eval_time=1";


TEST(DemoCliOnline, LearnsOnTheMovingGroupAndAKilledRunResumesToTheSameFiles) {
  const fs::path a = scratch("demo_cli_online", "a"), c = scratch("demo_cli_online", "c");
  const auto ra = run_cli("demo " + kTinyOnline + " --out " + a.string());
  ASSERT_EQ(ra.code, 0) << ra.output;
  EXPECT_NE(ra.output.find("[3/4] learn"), std::string::npos) << ra.output;
  const json s = json::parse(slurp(a / "summary.json"));
  EXPECT_EQ(s.at("status"), "complete");
  EXPECT_TRUE(s.at("optimisation").is_null());
  const json& l = s.at("learning");
  EXPECT_EQ(l.at("stage"), "learn");
  EXPECT_EQ(l.at("method"), "random");
  EXPECT_EQ(l.at("budget_seconds").get<double>(), 5);
  EXPECT_GE(l.at("learning_seconds").get<double>() + l.at("check_seconds").get<double>(), 5);
  EXPECT_GE(l.at("windows").get<int>(), 2);
  const json t = json::parse(slurp(a / "timing.json"));
  EXPECT_TRUE(t.at("stages").contains("learn"));
  EXPECT_FALSE(t.at("stages").contains("optimise"));
  EXPECT_TRUE(json::parse(slurp(a / "demo.json")).at("learn") == "online");

  // the replay: the assembly, the learning's sampled windows, then the learned gait from rest
  const Trajectory tr = decode_trajectory(slurp(a / "trajectory.mlt"));
  ASSERT_GE(tr.segments.size(), 3u);
  EXPECT_EQ(tr.segments.front().name, "assembly");
  EXPECT_EQ(tr.segments.back().name, "learned gait");
  for (std::size_t i = 1; i + 1 < tr.segments.size(); ++i)
    EXPECT_EQ(tr.segments[i].name.rfind("learning window ", 0), 0u) << tr.segments[i].name;
  EXPECT_EQ(json::parse(tr.learning).at("windows").size(), l.at("windows").get<std::size_t>());

  // the recorded gait is best.json's (or final.json's) genes scored off-line, as modloco evaluate scores them
  const std::string genome = s.at("best_gait").at("genome");
  const auto ev = run_cli("evaluate --params " + (a / genome).string() + " --group " + (a / "group.json").string());
  ASSERT_TRUE(ev.code == 0 || ev.code == 1) << ev.output;
  const auto at = ev.output.find("distance ");
  ASSERT_NE(at, std::string::npos) << ev.output;
  EXPECT_NEAR(std::stod(ev.output.substr(at + 9)), s.at("best_gait").at("distance").get<double>(), 1e-6);

  // killed once the learning has written its first checkpoint, then the same command again
  ASSERT_NO_FATAL_FAILURE(kill_at_first_checkpoint(kTinyOnline, c));
  const auto rc = run_cli("demo " + kTinyOnline + " --out " + c.string());
  ASSERT_EQ(rc.code, 0) << rc.output;
  EXPECT_NE(rc.output.find("resumed from its checkpoint"), std::string::npos) << rc.output;
  for (const char* f : kResults) EXPECT_EQ(slurp(a / f), slurp(c / f)) << f;
  for (const char* f : {"final.json", "checkpoint", "learning.mlt"}) EXPECT_EQ(slurp(a / f), slurp(c / f)) << f;

  // an on-line demo's folder is not continued off-line, nor with another method
  const auto offline = run_cli("demo " + kTiny + " --out " + c.string());
  EXPECT_EQ(offline.code, 2) << offline.output;
  EXPECT_NE(offline.output.find("holds a demo whose learn is \"online\""), std::string::npos) << offline.output;
  const auto spsa = run_cli("demo " + kTinyOnline + " --algo spsa --out " + c.string());
  EXPECT_EQ(spsa.code, 2) << spsa.output;
  fs::remove_all(a.parent_path());
}

TEST(DemoCliInput, SaysSoWhenNoGroupFormsAndStillWritesTheReplay) {
  // two modules far apart for half a second: nothing docks
  const fs::path d = scratch("demo_cli_nogroup", "x");
  const auto r = run_cli("demo --modules 2 --time 0.5 --seed 1 --out " + d.string());
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("no group formed"), std::string::npos) << r.output;
  const json s = json::parse(slurp(d / "summary.json"));
  EXPECT_EQ(s.at("group").at("status"), "single module");
  EXPECT_NE(s.at("status").get<std::string>().find("no group formed"), std::string::npos);
  EXPECT_TRUE(s.at("best_gait").is_null());
  EXPECT_EQ(decode_trajectory(slurp(d / "trajectory.mlt")).segments.size(), 1u);
  EXPECT_GT(fs::file_size(d / "replay.html"), 0u);
  EXPECT_FALSE(fs::exists(d / "best.json"));
  fs::remove_all(d.parent_path());
}

TEST(DemoCliInput, RefusesBadOptionsWithExitCode2AndWritesNothing) {
  const fs::path d = scratch("demo_cli_input", "x");
  for (const std::string bad : {"--modules 0", "--modules many", "--time -5", "--budget soon", "--budget 0", "--budget-stop soon",
                                "--algo nope", "--jobs 0", "--jobs -1", "--set no.such_key=1",
                                "--learn sometimes", "--learn online --algo sa", "--learn online --window 0",
                                "--config /nonexistent.toml", "--seed x", "--bogus"}) {
    const auto r = run_cli("demo " + bad + " --out " + d.string());
    EXPECT_EQ(r.code, 2) << bad << "\n" << r.output;
    EXPECT_FALSE(fs::exists(d)) << bad;
  }
  EXPECT_EQ(run_cli("demo").code, 2);  // --out is required
  // --resume needs a demo to continue
  const auto r = run_cli("demo --resume --out " + d.string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("no demo to resume"), std::string::npos) << r.output;
  // a folder holding something else, or another demo, is refused
  test::write_text(d / "notes.txt", "mine\n");
  const auto other = run_cli("demo --out " + d.string());
  EXPECT_EQ(other.code, 2) << other.output;
  test::write_text(d / "demo.json", R"({"format": "modloco demo", "version": 1, "seed": 7})");
  const auto mismatch = run_cli("demo --out " + d.string());
  EXPECT_EQ(mismatch.code, 2) << mismatch.output;
  EXPECT_NE(mismatch.output.find("holds a demo whose"), std::string::npos) << mismatch.output;
  EXPECT_FALSE(fs::exists(d / "world.json"));
  fs::remove_all(d.parent_path());
}

TEST(DemoCliInput, ADemoStartedWithOtherOptionsIsRefusedNamingTheOptionsThatDiffer) {
  // issue 22 item 16: the refusal named two config hashes and left the user to guess which option changed
  const fs::path d = scratch("demo_cli_other", "x");
  const std::string base = "demo --modules 2 --time 0.5 --seed 1";
  const auto first = run_cli(base + " --out " + d.string());
  ASSERT_EQ(first.code, 0) << first.output;
  const std::string before = slurp(d / "summary.json");

  const auto one = run_cli("demo --modules 3 --time 0.5 --seed 1 --out " + d.string());
  EXPECT_EQ(one.code, 2) << one.output;
  EXPECT_NE(one.output.find("holds a demo whose assembly.modules is 2, this one's is 3"), std::string::npos)
      << one.output;

  const auto two = run_cli(base + " --set dock.d_max_cm=0.5 --set world.arena_radius=0.4 --out " + d.string());
  EXPECT_EQ(two.code, 2) << two.output;
  for (const char* key : {"dock.d_max_cm is ", "world.arena_radius is ", "this one's are "})
    EXPECT_NE(two.output.find(key), std::string::npos) << key << "\n" << two.output;

  // the same options still continue (here: the demo is complete), and nothing was rewritten
  const auto same = run_cli(base + " --out " + d.string());
  EXPECT_EQ(same.code, 0) << same.output;
  EXPECT_EQ(slurp(d / "summary.json"), before);
  fs::remove_all(d.parent_path());
}

}  // namespace
}  // namespace modloco
