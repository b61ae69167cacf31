// The pipelines as library calls (modloco/experiments.hpp): they write what the command line writes, report
// progress only through their callbacks and print nothing themselves.
#include "modloco/experiments.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "cli/cli_run.hpp"
#include "modloco/config.hpp"
#include "modloco/world_file.hpp"

namespace modloco {
namespace {

namespace fs = std::filesystem;
using test::run_cli;
using test::scratch;
using test::slurp;

// six modules for two seconds in a small arena, without the figure
AssembleSettings small_assembly(const fs::path& out) {
  Scenario s;
  set_param(s, "assembly.modules", "6", "test");
  set_param(s, "assembly.seed", "5", "test");
  set_param(s, "assembly.time", "2", "test");
  set_param(s, "world.arena_radius", "0.2", "test");
  validate(s);
  AssembleSettings a;
  a.scenario = s;
  a.out = out;
  a.plot = false;
  return a;
}

TEST(Experiments, AssembleWritesWhatTheCommandLineWritesAndPrintsNothing) {
  const fs::path lib = scratch("experiments", "lib"), cli = scratch("experiments", "cli");
  AssembleSettings a = small_assembly(lib);
  a.record = RecordSettings{};
  double last = -1;
  int calls = 0;
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const AssembleResult r = assemble(a, [&](const AssembleProgress& p) {
    EXPECT_GE(p.fraction, last);
    EXPECT_DOUBLE_EQ(p.until, 2.0);
    last = p.fraction;
    ++calls;
  });
  EXPECT_EQ(testing::internal::GetCapturedStdout(), "");
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  EXPECT_GT(calls, 0);
  EXPECT_DOUBLE_EQ(last, 1.0);
  EXPECT_EQ(r.modules, 6);
  EXPECT_TRUE(r.recorded);

  const auto c = run_cli("assemble --modules 6 --seed 5 --time 2 --set world.arena_radius=0.2 --no-plot --record "
                         "--out " + cli.string());
  ASSERT_EQ(c.code, 0) << c.output;
  for (const char* f : {"world.json", "metrics.json", "metrics.csv", "trajectory.mlt"})
    EXPECT_EQ(slurp(lib / f), slurp(cli / f)) << f;
  fs::remove_all(lib.parent_path());
}

TEST(Experiments, AWorldThatCannotContinueIsRefusedBeforeAnythingIsWritten) {
  const fs::path d = scratch("experiments_refused", "w"), out = scratch("experiments_refused", "out");
  const AssembleSettings a = small_assembly(d);
  assemble(a);
  // the same world continued at another step: its step count is not its clock any more
  AssembleSettings b = a;
  set_param(b.scenario, "world.step", "0.002", "test");
  validate(b.scenario);
  b.load = (d / "world.json").string();
  b.out = out;
  try {
    assemble(b);
    FAIL() << "continued at another step";
  } catch (const WorldFileError& e) {
    EXPECT_NE(std::string(e.what()).find("steps: "), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(out));
  fs::remove_all(d.parent_path());
}

TEST(Experiments, TheDemoTellsItsStagesThroughItsEventsAndPrintsNothing) {
  // two modules far apart for half a second: nothing docks, the demo stops after the assembly
  const fs::path d = scratch("experiments_demo", "d");
  DemoSettings s;
  set_param(s.scenario, "assembly.modules", "2", "test");
  set_param(s.scenario, "assembly.time", "0.5", "test");
  validate(s.scenario);
  s.out = d;
  s.budget = "1m";
  s.budget_seconds = 60;
  s.replay_page = [](std::string_view trajectory) { return "page of " + std::to_string(trajectory.size()); };
  std::vector<std::string> stages, notes;
  int done = 0;
  DemoEvents ev;
  ev.stage = [&](int k, int count, const std::string& name, const std::string&) {
    EXPECT_EQ(count, 4);
    stages.push_back(std::to_string(k) + " " + name);
  };
  ev.done = [&](const std::string&) { ++done; };
  ev.note = [&](const std::string& text) { notes.push_back(text); };
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  const DemoResult r = run_demo(s, ev);
  EXPECT_EQ(testing::internal::GetCapturedStdout(), "");
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  EXPECT_EQ(r.status, DemoResult::Status::complete);
  EXPECT_FALSE(r.has_best);
  EXPECT_NE(r.stop_reason.find("no group formed"), std::string::npos) << r.stop_reason;
  EXPECT_EQ(stages, (std::vector<std::string>{"1 assemble", "2 group", "4 replay"}));
  EXPECT_EQ(done, 3);
  const std::string traj = slurp(d / "trajectory.mlt");
  EXPECT_EQ(slurp(d / "replay.html"), "page of " + std::to_string(traj.size()));
  const auto summary = nlohmann::json::parse(slurp(d / "summary.json"));
  EXPECT_EQ(summary.at("group").at("status"), "single module");

  // a finished demo is not run again
  const DemoResult again = run_demo(s, ev);
  EXPECT_EQ(again.status, DemoResult::Status::already_complete);
  EXPECT_FALSE(notes.empty());
  fs::remove_all(d.parent_path());
}

}  // namespace
}  // namespace modloco
