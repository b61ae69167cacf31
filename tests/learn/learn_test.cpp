// On-line learning: determinism, a killed run resumed equals an unbroken one, and windows in which an honesty
// check fires earn nothing. Short windows on the shipped 4-chain so that each test simulates seconds, not minutes.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "cli/cli_run.hpp"
#include "modloco/files.hpp"
#include "modloco/learn.hpp"
#include "modloco/optim/gait_problem.hpp"
#include "modloco/trajectory.hpp"

using namespace modloco;
namespace fs = std::filesystem;

namespace {
const std::string kGroup = std::string(MODLOCO_SOURCE_DIR) + "/data/groups/chain4.json";

// 0.5 s settle and blends, windows of 1 s; a new best is checked at h/2 only, as every window is, and from rest
// (the default --verify best) over 2 s
Scenario short_scenario() {
  Scenario s;
  s.locomotion.settle = 0.5;
  s.locomotion.transition = 0.5;
  s.locomotion.step_checks = 1;
  s.locomotion.eval_time = 2;
  return s;
}
LearnSettings short_settings(LearnMethod m) {
  LearnSettings ls;
  ls.method = m;
  ls.seed = 7;
  ls.window = 1;
  return ls;
}
fs::path scratch(const std::string& name) { return modloco::test::scratch("modloco_learn", name); }
std::string slurp(const fs::path& p) { return modloco::test::slurp(p); }

// a fresh folder: run_learning refuses to start over a checkpoint
fs::path fresh(const std::string& name) {
  const fs::path d = scratch(name);
  fs::remove_all(d);
  return d;
}
// the window of `genes` on a fresh group under `s`, where an injected bound makes a check fire: the same motion as
// the honest run that covered `honest_distance`, the verdict starting with `verdict`, and no reward
void expect_injected_artifact_earns_nothing(const Scenario& s, const WorldState& g, const std::vector<double>& genes,
                                            double window, int step_checks, double honest_distance,
                                            const std::string& verdict) {
  MovingGroup injected(s, g);
  const WindowResult bad = injected.run_window(genes, window, 20, step_checks);
  EXPECT_EQ(bad.distance, honest_distance) << "the bound changes the verdict, not the physics";
  EXPECT_EQ(bad.verdict.rfind(verdict, 0), 0u) << bad.verdict;
  EXPECT_EQ(bad.reward, 0);
}
}  // namespace

TEST(Learn, TheSameSeedWritesTheSameLogAndGenomes) {
  const Scenario s = short_scenario();
  const WorldState g = optim::load_gait_group(kGroup, s);
  for (LearnMethod m : {LearnMethod::spsa, LearnMethod::random}) {
    const fs::path a = fresh(std::string("det_a_") + to_string(m)), b = fresh(std::string("det_b_") + to_string(m));
    const LearnResult ra = run_learning(s, g, kGroup, short_settings(m), 8, a, false);
    const LearnResult rb = run_learning(s, g, kGroup, short_settings(m), 8, b, false);
    EXPECT_TRUE(ra.finished);
    EXPECT_EQ(ra.windows, 5u) << "0.5 s settle, then 1.5 s per window until 8 s";
    EXPECT_EQ(slurp(a / "log.csv"), slurp(b / "log.csv")) << to_string(m);
    EXPECT_EQ(slurp(a / "final.json"), slurp(b / "final.json")) << to_string(m);
    EXPECT_EQ(ra.best_genes, rb.best_genes);
    // another seed learns something else
    LearnSettings other = short_settings(m);
    other.seed = 8;
    const fs::path c = fresh(std::string("det_c_") + to_string(m));
    run_learning(s, g, kGroup, other, 8, c, false);
    EXPECT_NE(slurp(a / "log.csv"), slurp(c / "log.csv")) << to_string(m);
  }
}

TEST(Learn, AKilledRunResumedWritesWhatAnUnbrokenRunWrites) {
  const Scenario s = short_scenario();
  const WorldState g = optim::load_gait_group(kGroup, s);
  for (LearnMethod m : {LearnMethod::spsa, LearnMethod::random}) {
    const fs::path whole = fresh(std::string("whole_") + to_string(m)), cut = fresh(std::string("cut_") + to_string(m));
    run_learning(s, g, kGroup, short_settings(m), 9.5, whole, false);
    // stop after the third window (an odd one: SPSA is between its plus and its minus probe) ...
    const LearnResult first = run_learning(s, g, kGroup, short_settings(m), 9.5, cut, false,
                                           [](const LearnStep& st) { return st.window < 2; });
    EXPECT_FALSE(first.finished);
    EXPECT_EQ(first.windows, 3u);
    // ... then the process dies while the fourth window's row is written, before its checkpoint
    {
      std::ofstream log(cut / "log.csv", std::ios::app);
      log << "3,6.5000";
    }
    const LearnResult rest = run_learning(s, g, kGroup, short_settings(m), 9.5, cut, true);
    EXPECT_TRUE(rest.resumed);
    EXPECT_TRUE(rest.finished);
    EXPECT_EQ(rest.windows, 6u);
    for (const char* f : {"log.csv", "final.json", "checkpoint"})
      EXPECT_EQ(slurp(whole / f), slurp(cut / f)) << to_string(m) << ": " << f;
    EXPECT_EQ(fs::exists(whole / "best.json"), fs::exists(cut / "best.json"));
    if (fs::exists(whole / "best.json")) {
      EXPECT_EQ(slurp(whole / "best.json"), slurp(cut / "best.json"));
    }
  }
}

TEST(Learn, ResumeRefusesAnotherSeedAndAFolderWithoutCheckpoint) {
  const Scenario s = short_scenario();
  const WorldState g = optim::load_gait_group(kGroup, s);
  const fs::path d = fresh("refuse");
  EXPECT_THROW(run_learning(s, g, kGroup, short_settings(LearnMethod::spsa), 3, d, true), OutputDirError);
  EXPECT_FALSE(fs::exists(d)) << "a refused resume makes no folder";
  run_learning(s, g, kGroup, short_settings(LearnMethod::spsa), 3, d, false);
  EXPECT_THROW(run_learning(s, g, kGroup, short_settings(LearnMethod::spsa), 3, d, false), OutputDirError);
  LearnSettings other = short_settings(LearnMethod::spsa);
  other.seed = 99;
  EXPECT_THROW(run_learning(s, g, kGroup, other, 6, d, true), OutputDirError);
}

TEST(Learn, AWindowInWhichACheckFiresEarnsNothing) {
  Scenario s = short_scenario();
  const WorldState g = optim::load_gait_group(kGroup, s);
  // a gentle travelling wave of the pitch joints: honest, it earns its distance
  std::vector<double> wave(24);
  for (int m = 0; m < 4; ++m) {
    wave[6 * m + 0] = 0, wave[6 * m + 1] = 0, wave[6 * m + 2] = 0.5;                     // yaw still
    wave[6 * m + 3] = 0.5, wave[6 * m + 4] = 0.2 * m, wave[6 * m + 5] = 0.5;             // pitch swings
  }
  MovingGroup honest(s, g);
  const WindowResult ok = honest.run_window(wave, 2, 20, 0);
  EXPECT_EQ(ok.verdict, "");
  EXPECT_GT(ok.distance, 0);
  EXPECT_DOUBLE_EQ(ok.reward, ok.distance * 20 / 2);
  // the same window with the penetration bound below any contact: the injected artifact, same motion, no reward
  s.locomotion.max_depth = 0;
  expect_injected_artifact_earns_nothing(s, g, wave, 2, 0, ok.distance, "penetration: ");
  // a real artifact: every pitch joint slammed through its range in phase 6 times a second lifts the group
  Scenario fast = short_scenario();
  fast.locomotion.frequency = 6;
  std::vector<double> slam(24);
  for (int m = 0; m < 4; ++m) {
    slam[6 * m + 2] = 0.5;
    slam[6 * m + 3] = 1, slam[6 * m + 5] = 0.5;
  }
  MovingGroup jumping(fast, g);
  const WindowResult jump = jumping.run_window(slam, 2, 20, 0);
  EXPECT_FALSE(jump.verdict.empty()) << "distance " << jump.distance << " rise " << jump.measures.max_rise;
  EXPECT_EQ(jump.reward, 0);
}

TEST(Learn, EveryWindowIsRunAgainAtFinerStepsAndANewBestAtAsManyAsOffLine) {
  Scenario s = short_scenario();
  s.locomotion.step_checks = 2;
  s.locomotion.half_step_min = 0;         // every window is checked, however short its distance
  s.locomotion.half_step_tolerance = 100;  // and passes, whatever its finer distances: here only their count matters
  const WorldState g = optim::load_gait_group(kGroup, s);
  const std::vector<double> genes(24, 0.45);
  MovingGroup a(s, g);
  // no best to beat: the window is a new best and gets locomotion.step_checks re-runs (h/2, h/4)
  const WindowResult first = a.run_window(genes, 1, 20, 1, -1);
  ASSERT_EQ(first.verdict, "");
  ASSERT_EQ(first.finer.size(), 2u);
  EXPECT_EQ(first.finer[0].step, 0.0005);
  EXPECT_EQ(first.finer[1].step, 0.00025);
  EXPECT_DOUBLE_EQ(first.check_seconds, 2 * 1.5);
  // not a new best: window_step_checks re-runs only
  const WindowResult second = a.run_window(genes, 1, 20, 1);
  EXPECT_EQ(second.finer.size(), 1u);
  // the injected artifact: a distance that moves at all with the step fails, and earns nothing
  s.locomotion.half_step_tolerance = 0;
  expect_injected_artifact_earns_nothing(s, g, genes, 1, 1, first.distance, "step-dependent: ");
}

TEST(Learn, ALearnerNeverKeepsAWindowThatACheckRejected) {
  Scenario s = short_scenario();
  s.locomotion.max_depth = 0;  // every window fails the penetration check
  const WorldState g = optim::load_gait_group(kGroup, s);
  for (LearnMethod m : {LearnMethod::spsa, LearnMethod::random}) {
    const fs::path d = fresh(std::string("rejected_") + to_string(m));
    const LearnResult r = run_learning(s, g, kGroup, short_settings(m), 6, d, false);
    EXPECT_EQ(r.best, 0);
    EXPECT_TRUE(r.best_genes.empty());
    EXPECT_FALSE(fs::exists(d / "best.json")) << "no honest window, no best";
    std::istringstream log(slurp(d / "log.csv"));
    std::string line;
    std::getline(log, line);
    int rows = 0;
    while (std::getline(log, line)) {
      ++rows;
      EXPECT_NE(line.find(",0.000000,0.000000,"), std::string::npos) << line;  // reward and best are 0
      EXPECT_NE(line.find("\"penetration: "), std::string::npos) << line;
    }
    EXPECT_EQ(rows, 4) << "0.5 s settle, then 1.5 s per window until 6 s";
  }
}

TEST(Learn, AGroupContinuedFromItsSnapshotMovesBitForBitAsTheOriginal) {
  const Scenario s = short_scenario();
  const WorldState g = optim::load_gait_group(kGroup, s);
  std::vector<double> genes(24, 0.4);
  MovingGroup a(s, g);
  a.run_window(genes, 1, 20, 1);
  MovingGroup b(s, g, a.snapshot());
  genes[4] = 0.9;
  const WindowResult ra = a.run_window(genes, 1, 20, 1), rb = b.run_window(genes, 1, 20, 1);
  EXPECT_EQ(ra.distance, rb.distance);
  EXPECT_EQ(ra.measures.max_rise, rb.measures.max_rise);
  EXPECT_EQ(a.world().centre_of_mass()[0], b.world().centre_of_mass()[0]);
}

TEST(Learn, SettingsOutsideTheirRangesAreNamed) {
  LearnSettings ls;
  EXPECT_EQ(ls.problem(), "");
  ls.window = 0;
  EXPECT_EQ(ls.problem().rfind("window:", 0), 0u);
  ls = {};
  ls.perturbation = 0.7;
  EXPECT_EQ(ls.problem().rfind("perturbation:", 0), 0u);
  EXPECT_THROW(parse_learn_method("powell"), std::invalid_argument);
  EXPECT_EQ(parse_learn_method("random"), LearnMethod::random);
}

TEST(Learn, APerturbedClosedLoopRunKilledAndResumedWritesWhatAnUnbrokenRunWrites) {
  Scenario s = short_scenario();
  s.cpg.feedback_pitch = 6;
  s.cpg.feedback_yaw = -2;
  const WorldState g = optim::load_gait_group(kGroup, s);
  // freeze strikes before the kill (its held angles come back from the checkpoint), rough after it (its clear
  // disc is found in the world loaded from the checkpoint); slope and heavy, both before
  struct Case {
    const char* perturb;
    double at;
  } cases[] = {{"freeze:1", 3.5}, {"rough:0.004", 5}, {"slope:5", 2}, {"heavy:2", 2}};
  const fs::path plain = fresh("pplain");
  run_learning(s, g, kGroup, short_settings(LearnMethod::spsa), 9.5, plain, false);
  for (const Case& c : cases) {
    LearnSettings ls = short_settings(LearnMethod::spsa);
    ls.perturb = parse_perturbation(c.perturb);
    ls.perturb_at = c.at;
    const std::string name = std::string(c.perturb).substr(0, std::string(c.perturb).find(':'));
    const fs::path whole = fresh("pwhole_" + name), cut = fresh("pcut_" + name);
    run_learning(s, g, kGroup, ls, 9.5, whole, false);
    const LearnResult first =
        run_learning(s, g, kGroup, ls, 9.5, cut, false, [](const LearnStep& st) { return st.window < 2; });
    ASSERT_EQ(first.windows, 3u);
    const LearnResult rest = run_learning(s, g, kGroup, ls, 9.5, cut, true);
    EXPECT_TRUE(rest.finished);
    for (const char* f : {"log.csv", "final.json", "checkpoint"})
      EXPECT_EQ(slurp(whole / f), slurp(cut / f)) << c.perturb << ": " << f;
    const nlohmann::json cp = nlohmann::json::parse(slurp(whole / "checkpoint"));
    EXPECT_EQ(cp["perturbation"]["kind"], to_string(ls.perturb)) << c.perturb;
    EXPECT_TRUE(cp["learner"]["perturbed"].get<bool>()) << c.perturb;
    if (name != "rough")  // the group does not reach the field in 3 s (EachPerturbationChangesTheMotion... does)
      EXPECT_NE(slurp(plain / "log.csv"), slurp(whole / "log.csv")) << c.perturb << ": it changed nothing";
  }
}

TEST(Learn, EachPerturbationChangesTheMotionOfTheNextWindow) {
  const Scenario s = short_scenario();
  const WorldState g = optim::load_gait_group(kGroup, s);
  std::vector<double> genes(24, 0.4);
  // the rough field keeps clear of where the group lies, so its first boxes are met a few centimetres later
  constexpr int kWindows = 6;
  MovingGroup plain(s, g);
  plain.run_window(genes, 1, 20, 0);
  std::vector<double> base;
  for (int i = 0; i < kWindows; ++i) base.push_back(plain.run_window(genes, 1, 20, 0).distance);
  for (const char* kind : {"freeze:0", "slope:5", "rough", "heavy:3:2"}) {
    MovingGroup m(s, g);
    m.run_window(genes, 1, 20, 0);
    m.perturb(parse_perturbation(kind));
    EXPECT_THROW(m.perturb(parse_perturbation("slope")), std::invalid_argument) << "one perturbation per run";
    int first_change = -1;
    for (int i = 0; i < kWindows && first_change < 0; ++i)
      if (m.run_window(genes, 1, 20, 0).distance != base[static_cast<std::size_t>(i)]) first_change = i;
    EXPECT_GE(first_change, 0) << kind << ": no window moved otherwise";
    if (std::string(kind) != "rough") EXPECT_EQ(first_change, 0) << kind << ": the very next window changes";
  }
  MovingGroup m(s, g);
  EXPECT_THROW(m.perturb(parse_perturbation("freeze:4")), std::invalid_argument) << "chain4 has modules 0..3";
}

TEST(Learn, TheRoughFieldIsFixedInTheWorldAndKeepsClearOfTheGroup) {
  Perturbation p = parse_perturbation("rough:0.004");
  p.seed = 3;
  p.clear_centre = {0.1, 0, 0};
  p.clear_radius = 0.2;
  const auto a = rough_field(p, {0, 0, 0}, 0.5), b = rough_field(p, {0.3, 0, 0}, 0.5);
  ASSERT_GT(a.size(), 100u);
  std::size_t shared = 0;
  for (const auto& [c, size] : a) {
    EXPECT_GE(std::hypot(c[0] - 0.1, c[1]), 0.2);
    EXPECT_LE(size[2], 0.004);
    EXPECT_GE(size[2], 0.001);
    EXPECT_EQ(c[2], size[2] / 2) << "standing on the ground";
    for (const auto& o : b) shared += o == std::make_pair(c, size);
  }
  EXPECT_GT(shared, 50u) << "two windows' fields agree where they overlap";
  p.seed = 4;
  EXPECT_NE(rough_field(p, {0, 0, 0}, 0.5), a);
}

TEST(Learn, PerturbationsAreParsedAndBadOnesNamed) {
  EXPECT_EQ(to_string(parse_perturbation("freeze:2")), "freeze:2");
  EXPECT_EQ(parse_perturbation("slope").value, 5);
  EXPECT_EQ(parse_perturbation("slope:-3").value, -3);
  EXPECT_EQ(parse_perturbation("rough").value, 0.003);
  EXPECT_EQ(parse_perturbation("heavy:1").value, 1.2);
  EXPECT_EQ(parse_perturbation("heavy:1:1.5").module, 1);
  for (const char* bad : {"", "freeze", "freeze:x", "freeze:-1", "slope:90", "slope:5:1", "rough:0.5", "heavy:1:0",
                          "heavy:1:nan", "wobble"})
    EXPECT_THROW(parse_perturbation(bad), std::invalid_argument) << bad;
  LearnSettings ls;
  ls.perturb_at = -1;
  EXPECT_EQ(ls.problem().rfind("perturb_at:", 0), 0u);
}

TEST(Learn, ARunBranchedIntoAPerturbationOnResumeIsTheUnbrokenPerturbedRun) {
  const Scenario s = short_scenario();
  const WorldState g = optim::load_gait_group(kGroup, s);
  LearnSettings perturbed = short_settings(LearnMethod::spsa);
  perturbed.perturb = parse_perturbation("heavy:1");
  perturbed.perturb_at = 3.5;
  const fs::path whole = fresh("branch_whole"), cut = fresh("branch_cut");
  run_learning(s, g, kGroup, perturbed, 8, whole, false);
  // the plain run up to 3.5 s, then resumed with the perturbation that strikes there
  run_learning(s, g, kGroup, short_settings(LearnMethod::spsa), 3.5, cut, false);
  run_learning(s, g, kGroup, perturbed, 8, cut, true);
  for (const char* f : {"log.csv", "final.json", "checkpoint"}) EXPECT_EQ(slurp(whole / f), slurp(cut / f)) << f;
  // once it has struck, another perturbation (or none) is refused
  LearnSettings other = perturbed;
  other.perturb = parse_perturbation("heavy:2");
  EXPECT_THROW(run_learning(s, g, kGroup, other, 9.5, cut, true), OutputDirError);
  EXPECT_THROW(run_learning(s, g, kGroup, short_settings(LearnMethod::spsa), 9.5, cut, true), OutputDirError);
}

// The replay of a learning run (docs/learning.md, "Replay"): windows of 0.25 s after 0.25 s blends, 10 windows; a
// window is sampled every ceil(10 / 8) = 2, so windows 0, 2, 4, 6, 8 and the best honest one are kept.
TEST(Learn, ARecordedRunKeepsTheSampledAndTheBestWindowsAndAKilledRunResumesToTheSameReplay) {
  Scenario s = short_scenario();
  s.locomotion.transition = 0.25;
  const WorldState g = optim::load_gait_group(kGroup, s);
  LearnSettings ls = short_settings(LearnMethod::random);
  ls.window = 0.25;
  ls.record = true;
  LearnSettings unrecorded = ls;
  unrecorded.record = false;
  const double budget = 5.5;
  const fs::path plain = fresh("rec_plain"), whole = fresh("rec_whole"), cut = fresh("rec_cut");
  run_learning(s, g, kGroup, unrecorded, budget, plain, false);
  const LearnResult r = run_learning(s, g, kGroup, ls, budget, whole, false);
  ASSERT_EQ(r.windows, 10u);
  EXPECT_EQ(slurp(plain / "log.csv"), slurp(whole / "log.csv")) << "recording changes nothing of the run";
  EXPECT_FALSE(fs::exists(plain / "trajectory.mlt"));

  const Trajectory t = decode_trajectory(slurp(whole / "trajectory.mlt"));
  const nlohmann::json l = nlohmann::json::parse(t.learning);
  ASSERT_EQ(l.at("windows").size(), 10u);
  // every window's time, reward and best as log.csv has them; the best honest window is the last to raise `best`
  std::istringstream log(slurp(whole / "log.csv"));
  std::string row;
  std::getline(log, row);
  std::set<std::uint64_t> expected = {0, 2, 4, 6, 8};
  double best_before = 0;
  std::int64_t best_window = -1;
  for (std::int64_t w = 0; std::getline(log, row); ++w) {
    std::vector<std::string> f;
    std::istringstream cells(row);
    for (std::string c; f.size() < 6 && std::getline(cells, c, ',');) f.push_back(c);
    ASSERT_EQ(f.size(), 6u) << row;
    EXPECT_EQ(l["windows"][static_cast<std::size_t>(w)][0].get<double>(), std::stod(f[1])) << w;
    EXPECT_EQ(l["windows"][static_cast<std::size_t>(w)][1].get<double>(), std::stod(f[4])) << w;
    EXPECT_EQ(l["windows"][static_cast<std::size_t>(w)][2].get<double>(), std::stod(f[5])) << w;
    if (std::stod(f[5]) > best_before) {
      best_before = std::stod(f[5]);
      best_window = w;
    }
  }
  ASSERT_GE(best_window, 0) << "some window must be honest for this test to see the best kept";
  expected.insert(static_cast<std::uint64_t>(best_window));  // an earlier best between samples has left
  const auto kept = l.at("segments").get<std::vector<std::uint64_t>>();
  EXPECT_EQ(std::set<std::uint64_t>(kept.begin(), kept.end()), expected);
  ASSERT_EQ(t.segments.size(), kept.size());
  for (std::size_t i = 0; i < kept.size(); ++i) {
    const TrajectorySegment& seg = t.segments[i];
    EXPECT_EQ(seg.name.rfind("learning window " + std::to_string(kept[i]) + " at ", 0), 0u) << seg.name;
    EXPECT_EQ(seg.modules.size(), 4u);
    EXPECT_NEAR(seg.times.back() - seg.times.front(), 0.5, 1e-9) << "the blend and the window";
    EXPECT_GE(seg.frames(), 15u);
  }
  EXPECT_FALSE(fs::exists(whole / "trajectory.mlt.pending"));

  // killed after window 4's checkpoint, before the replay file was rewritten: the rewrite fails here (a folder in
  // its way), which leaves the folder as such a kill would
  std::string before;
  EXPECT_ANY_THROW(run_learning(s, g, kGroup, ls, budget, cut, false, [&](const LearnStep& st) {
    if (st.window == 3) {
      before = slurp(cut / "trajectory.mlt");
      fs::remove(cut / "trajectory.mlt");
      fs::create_directory(cut / "trajectory.mlt");
    }
    return true;
  }));
  EXPECT_EQ(nlohmann::json::parse(slurp(cut / "checkpoint"))["learner"]["windows"], 5) << "window 4's checkpoint";
  ASSERT_TRUE(fs::exists(cut / "trajectory.mlt.pending")) << "window 4, kept, waits in the pending file";
  fs::remove(cut / "trajectory.mlt");
  modloco::test::write_text(cut / "trajectory.mlt", before);
  fs::rename(cut / "trajectory.mlt.pending", cut / "aside");
  EXPECT_THROW(run_learning(s, g, kGroup, ls, budget, cut, true), OutputDirError) << "window 4 is in neither file";
  fs::rename(cut / "aside", cut / "trajectory.mlt.pending");
  const LearnResult rest = run_learning(s, g, kGroup, ls, budget, cut, true);
  EXPECT_TRUE(rest.finished);
  for (const char* f : {"log.csv", "final.json", "checkpoint", "trajectory.mlt"})
    EXPECT_EQ(slurp(whole / f), slurp(cut / f)) << f;
  EXPECT_FALSE(fs::exists(cut / "trajectory.mlt.pending"));
}

// issue 18: a window that passes every on-line check but fails from rest (`modloco evaluate`'s check) is not kept
// as the best. Found by a search over seeds: SPSA seed 1's fourth window earns 2.03 m / 20 s on-line; from rest
// (2 s here) it is step-dependent and bounces.
TEST(Learn, AWindowThatFailsFromRestIsNotKeptAsTheBest) {
  const Scenario s = short_scenario();
  const WorldState g = optim::load_gait_group(kGroup, s);
  auto rows = [](const fs::path& log) {
    std::vector<std::string> r;
    std::istringstream in(slurp(log));
    for (std::string line; std::getline(in, line);) r.push_back(line);
    return r;
  };
  auto genes = [](const fs::path& f) {
    return nlohmann::json::parse(slurp(f))["genes"].get<std::vector<double>>();
  };
  auto field = [](const std::string& row, int k) {  // the k-th comma-separated field (the leading numeric ones)
    std::size_t a = 0;
    for (int i = 0; i < k; ++i) a = row.find(',', a) + 1;
    return row.substr(a, row.find(',', a) - a);
  };
  auto run = [&](LearnVerify v, double budget) {
    LearnSettings ls = short_settings(LearnMethod::spsa);
    ls.seed = 1;
    ls.verify = v;
    const fs::path d = fresh(std::string("rest_") + to_string(v));
    run_learning(s, g, kGroup, ls, budget, d, false);
    return d;
  };
  // the default: the fourth window keeps its on-line reward for SPSA, fails from rest, and the best stays an
  // earlier window's from-rest score
  EXPECT_EQ(LearnSettings{}.verify, LearnVerify::best);
  const fs::path bd = run(LearnVerify::best, 6.5);
  const std::vector<std::string> best = rows(bd / "log.csv");
  ASSERT_EQ(best.size(), 5u);
  EXPECT_EQ(best[0], "window,time_s,checks_s,probe,reward,best,distance,mean_amplitude,theta_step,verdict,rest,"
                     "rest_verdict");
  EXPECT_EQ(best[4].rfind("3,6.500000,", 0), 0u);
  EXPECT_NE(best[4].find(",minus,2.028473,1.644354,"), std::string::npos) << best[4];
  EXPECT_NE(best[4].find(",\"\",0.000000,\"step-dependent: "), std::string::npos)
      << "passed on-line, rejected from rest: " << best[4];
  // best.json is a window that passes from rest, with the score it had there (m / 20 s; 2 s measured)
  const nlohmann::json kept = nlohmann::json::parse(slurp(bd / "best.json"));
  const Evaluation checked = evaluate_genes(s, g, Encoding::harmonic, kept["genes"].get<std::vector<double>>());
  EXPECT_FALSE(checked.rejected) << checked.reason;
  EXPECT_DOUBLE_EQ(checked.fitness * 10, kept["meta"]["rest_reward"].get<double>());
  EXPECT_NEAR(std::stod(field(best[4], 5)), checked.fitness * 10, 1e-6) << "the log's best is that score";
  // learner: the window earns SPSA nothing, so theta moves otherwise from there
  const fs::path ld = run(LearnVerify::learner, 6.5);
  const std::vector<std::string> learner = rows(ld / "log.csv");
  ASSERT_EQ(learner.size(), 5u);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(best[i], learner[i]) << "the same until the failed window";
  EXPECT_NE(learner[4].find(",minus,0.000000,1.644354,"), std::string::npos) << learner[4];
  EXPECT_NE(learner[4].find("\"from rest: step-dependent: "), std::string::npos) << learner[4];
  EXPECT_NE(genes(ld / "final.json"), genes(bd / "final.json"));
  // off: the log of earlier versions, the best the on-line reward; the first window moved as the checked run's
  const fs::path od = run(LearnVerify::off, 2);
  const std::vector<std::string> off = rows(od / "log.csv");
  ASSERT_EQ(off.size(), 2u);
  EXPECT_EQ(off[0], "window,time_s,checks_s,probe,reward,best,distance,mean_amplitude,theta_step,verdict");
  for (int k : {3, 4, 6}) EXPECT_EQ(field(off[1], k), field(best[1], k)) << k;
  EXPECT_EQ(field(off[1], 5), field(off[1], 4));
  EXPECT_LT(std::stod(field(off[1], 2)), std::stod(field(best[1], 2))) << "the from-rest check's time is counted";
  // such a folder (an earlier version's) resumes only as it began, and the refusal says how
  LearnSettings ls = short_settings(LearnMethod::spsa);
  ls.seed = 1;
  try {
    run_learning(s, g, kGroup, ls, 3.5, od, true);
    ADD_FAILURE() << "resumed a run without the check with it";
  } catch (const OutputDirError& e) {
    EXPECT_NE(std::string(e.what()).find("resume it with --verify off"), std::string::npos) << e.what();
  }
}

// --remeasure and --restart (docs/learning.md, "Re-measuring and restarts"): every N-th window of the random search
// runs its best point again and that point's reward becomes the mean of its windows; after N windows without a new
// best point the search starts from a fresh point. A killed run with both resumes exactly.
TEST(Learn, TheRandomSearchReMeasuresItsBestPointAndRestartsWhenStuck) {
  const Scenario s = short_scenario();
  const WorldState g = optim::load_gait_group(kGroup, s);
  auto rows = [](const fs::path& log) {
    std::vector<std::vector<std::string>> r;
    std::istringstream in(slurp(log));
    std::string line;
    std::getline(in, line);
    while (std::getline(in, line)) {
      std::vector<std::string> f;
      std::size_t a = 0;
      for (int k = 0; k < 6; ++k) {
        const std::size_t c = line.find(',', a);
        f.push_back(line.substr(a, c - a));
        a = c + 1;
      }
      r.push_back(f);  // window, time_s, checks_s, probe, reward, best
    }
    return r;
  };
  auto online = [](const fs::path& f) {
    return nlohmann::json::parse(slurp(f))["meta"]["online_reward"].get<double>();
  };
  LearnSettings ls = short_settings(LearnMethod::random);
  ls.remeasure = 3;
  ls.restart = 2;
  ls.verify = LearnVerify::off;  // (no from-rest checks: they do not touch the learner here, and cost seconds)
  const fs::path whole = fresh("restart_whole"), cut = fresh("restart_cut");
  run_learning(s, g, kGroup, ls, 15.5, whole, false);
  const auto w = rows(whole / "log.csv");
  ASSERT_EQ(w.size(), 10u);
  // the labels the rule gives, replayed from the rewards the log has, and the best point's reward at the end
  int restarts = 0, agains = 0;
  double best_point = -1;
  std::size_t n = 0, stall = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    std::string label = "probe";
    if (best_point < 0) {
      label = "start";
    } else if (stall >= 2) {
      label = "restart";
      best_point = -1;
      stall = 0;
      ++restarts;
    } else if ((i + 1) % 3 == 0) {
      label = "again";
      ++agains;
    }
    EXPECT_EQ(w[i][3], label) << "window " << i;
    const double x = std::stod(w[i][4]);
    if (label == "again") {
      best_point = (best_point * n + x) / (n + 1);
      ++n;
      ++stall;
    } else if (x > best_point) {
      best_point = x;
      n = 1;
      stall = 0;
    } else {
      ++stall;
    }
  }
  EXPECT_GE(restarts, 1);
  EXPECT_GE(agains, 1);
  EXPECT_NEAR(online(whole / "final.json"), best_point, 1e-5) << "the best point's reward: the mean of its windows";
  // killed after the sixth window and resumed: the same files
  const LearnResult first =
      run_learning(s, g, kGroup, ls, 15.5, cut, false, [](const LearnStep& st) { return st.window < 5; });
  EXPECT_FALSE(first.finished);
  run_learning(s, g, kGroup, ls, 15.5, cut, true);
  for (const char* f : {"log.csv", "final.json", "checkpoint"}) EXPECT_EQ(slurp(whole / f), slurp(cut / f)) << f;
  EXPECT_EQ(LearnSettings{}.remeasure, 0) << "the seed's search by default";
  EXPECT_EQ(LearnSettings{}.restart, 0);
  LearnSettings bad = short_settings(LearnMethod::spsa);
  bad.restart = 3;
  EXPECT_EQ(bad.problem().rfind("restart:", 0), 0u);
  bad = short_settings(LearnMethod::random);
  bad.remeasure = 1;
  EXPECT_EQ(bad.problem().rfind("remeasure:", 0), 0u);
}

// --start-amplitude X: the start point draws its amplitude genes (every third, from the first) in [X, 1] from the
// very numbers it would have drawn in [0, 1]; the other genes are the default start's
TEST(Learn, AStartAmplitudeRaisesOnlyTheStartPointsAmplitudeGenes) {
  const Scenario s = short_scenario();
  const WorldState g = optim::load_gait_group(kGroup, s);
  auto start_point = [&](double lo, const std::string& name) {
    LearnSettings ls = short_settings(LearnMethod::random);
    ls.verify = LearnVerify::off;
    ls.start_amplitude = lo;
    const fs::path d = fresh(name);
    run_learning(s, g, kGroup, ls, 2, d, false);  // one window: the start point, which the search then holds
    return nlohmann::json::parse(slurp(d / "final.json"))["genes"].get<std::vector<double>>();
  };
  const std::vector<double> plain = start_point(0, "start_plain"), high = start_point(0.6, "start_high");
  ASSERT_EQ(plain.size(), 24u);
  ASSERT_EQ(high.size(), 24u);
  for (std::size_t k = 0; k < plain.size(); ++k)
    if (k % 3 == 0) {
      EXPECT_GE(high[k], 0.6) << k;
      EXPECT_NEAR(high[k], 0.6 + 0.4 * plain[k], 1e-12) << k;
    } else {
      EXPECT_EQ(high[k], plain[k]) << k;
    }
  LearnSettings bad;
  bad.start_amplitude = 1;
  EXPECT_EQ(bad.problem().rfind("start_amplitude:", 0), 0u);
}
