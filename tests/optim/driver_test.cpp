// The driver end to end on surrogates: every algorithm improves, bad settings are refused before anything is
// evaluated, results do not depend on the number of worker processes, and a run killed with SIGKILL (or
// stopped with SIGINT) and resumed ends with byte-identical files.
#include "modloco/optim/driver.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <nlohmann/json.hpp>
#include <random>

#include "io/gnuplot_ranges.hpp"
#include "modloco/optim/algorithms.hpp"
#include "modloco/rng.hpp"
#include "optim/surrogates.hpp"

using namespace modloco::optim;
using namespace optim_test;
using nlohmann::json;

namespace {

// tests remove their folders when they pass; the per-process scratch folder goes at the end if it is empty
class ScratchCleanup : public ::testing::Environment {
 public:
  void TearDown() override {
    std::error_code ec;
    fs::remove(scratch_base(), ec);
  }
};
[[maybe_unused]] ::testing::Environment* const kScratchCleanup =
    ::testing::AddGlobalTestEnvironment(new ScratchCleanup);

Settings make_settings(const std::string& algo, double budget, std::uint64_t seed = 1) {
  Settings s;
  s.algo = algo;
  s.seed = seed;
  s.budget_seconds = budget;
  s.meta_json = R"({"config": {"group": "surrogate"}, "note": "test"})";
  return s;
}

std::vector<std::string> csv_rows(const fs::path& p) {
  std::vector<std::string> rows;
  std::stringstream ss(slurp(p));
  std::string line;
  std::getline(ss, line);  // header
  while (std::getline(ss, line)) rows.push_back(line);
  return rows;
}

double column(const std::string& row, int c) {
  std::stringstream ss(row);
  std::string cell;
  for (int i = 0; i <= c; ++i) std::getline(ss, cell, ',');
  return std::stod(cell);
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

}  // namespace

TEST(OptimDriver, EveryAlgorithmImprovesOnASurrogate) {
  const Problem p = sphere(6);
  for (const auto& a : algorithms()) {
    SCOPED_TRACE(a.name);
    const fs::path dir = fresh_dir("improve_" + std::to_string(&a - &algorithms()[0]));
    SerialEvaluator ev(p);
    // 700 evaluations of 20 simulated seconds; one-at-a-time algorithms get fewer steps' worth of checkpoints
    Settings s = make_settings(a.name, 700 * 20.0);
    const RunResult r = run_optimisation(p, ev, s, dir, false);
    EXPECT_EQ(r.status, RunStatus::complete);
    EXPECT_GE(r.sim_seconds, s.budget_seconds);
    EXPECT_EQ(r.unused_prefetch, 0u) << "prefetched candidates that were never asked for";
    const auto rows = csv_rows(dir / "log.csv");
    ASSERT_EQ(rows.size(), r.steps + 1 + (r.cut ? 1 : 0));  // a budget cut inside a step adds that step's row
    const double first = column(rows.front(), 3), last = column(rows.back(), 3);
    EXPECT_EQ(last, r.best.fitness);
    // the error (distance to the optimum, squared) at least halves from the best of the starting point(s)
    EXPECT_LE(-last, 0.5 * -first) << "from " << first << " to " << last;
    for (std::size_t i = 1; i < rows.size(); ++i) EXPECT_GE(column(rows[i], 3), column(rows[i - 1], 3));
    // best.json re-scores to the same number, bit for bit
    const json best = json::parse(slurp(dir / "best.json"));
    Genes g;
    for (const auto& v : best.at("genes")) g.push_back(v.get<double>());
    const Evaluation again = p.fitness(g);
    EXPECT_EQ(std::memcmp(&again.fitness, &r.best.fitness, sizeof(double)), 0);
    EXPECT_EQ(best.at("fitness").get<double>(), r.best.fitness);
    EXPECT_EQ(best.at("info"), again.info);
    EXPECT_EQ(best.at("algo"), a.name);
    EXPECT_EQ(best.at("status"), "complete");
    EXPECT_EQ(best.at("meta").at("config").at("group"), "surrogate");
    EXPECT_EQ(best.at("evaluations").get<std::uint64_t>(), r.evaluations);
    EXPECT_TRUE(fs::exists(dir / "checkpoint"));
    EXPECT_TRUE(fs::exists(dir / "progress.gp"));
    if (r.plotted) {
      EXPECT_GT(fs::file_size(dir / "progress.png"), 0u);
      EXPECT_GT(fs::file_size(dir / "progress.svg"), 0u);
    }
    fs::remove_all(dir);
  }
}

TEST(OptimDriver, CmaesAndGaImproveOnRastrigin) {
  const Problem p = rastrigin(4);
  for (const std::string algo : {"ga", "cmaes"}) {
    SCOPED_TRACE(algo);
    const fs::path dir = fresh_dir("rastrigin_" + algo);
    SerialEvaluator ev(p);
    const RunResult r = run_optimisation(p, ev, make_settings(algo, 1500 * 20.0), dir, false);
    const auto rows = csv_rows(dir / "log.csv");
    EXPECT_LE(-r.best.fitness, 0.5 * -column(rows.front(), 3));
    fs::remove_all(dir);
  }
}

TEST(OptimDriver, BadSettingsAreRefusedByNameBeforeAnyEvaluation) {
  Problem p = sphere(4);
  auto calls = std::make_shared<int>(0);
  auto inner = p.fitness;
  p.fitness = [calls, inner](const Genes& x) {
    ++*calls;
    return inner(x);
  };
  const fs::path dir = fresh_dir("bad");
  SerialEvaluator ev(p);
  struct Case {
    std::string algo;
    std::map<std::string, std::string> options;
    double budget;
    std::string expect;
  };
  const std::vector<Case> cases = {
      {"hill-climb", {}, 100, "unknown algorithm 'hill-climb'"},
      {"ga", {{"pm", "1.5"}}, 100, "option 'pm' = '1.5' is out of range [0, 1]"},
      {"ga", {{"population", "1"}}, 100, "option 'population' = '1' is out of range"},
      {"ga", {{"population", "20"}}, 100, "option 'parents' (30) must not exceed 'population' (20)"},
      {"ga", {{"children", "abc"}}, 100, "option 'children' = 'abc' is not a finite number"},
      {"ga", {{"children", "7.5"}}, 100, "option 'children' = '7.5' is not a whole number"},
      {"ga", {{"mutation", "gaussian"}}, 100, "option 'mutation' = 'gaussian' is not one of one, gene"},
      {"ga", {{"temperature", "3"}}, 100, "algorithm 'ga': no option 'temperature'"},
      {"sa", {{"t0", "-1"}}, 100, "option 't0' = '-1' is out of range"},
      {"sa", {{"k0", "1"}}, 100, "option 'k0' = '1' is out of range [2"},
      {"random", {{"sigma", "0"}}, 100, "option 'sigma' = '0' is out of range"},
      {"cmaes", {{"population", "3"}}, 100, "refused its settings (population 3"},
      {"cmaes", {{"cc", "2"}}, 100, "option 'cc' = '2' is out of range [-1, 1]"},
      {"cmaes", {{"force_bounds", "maybe"}}, 100, "option 'force_bounds' = 'maybe' is not true or false"},
      {"pagmo:sade", {{"population", "5"}}, 100, "option 'population' = '5' is out of range [7"},
      {"sa", {}, -5, "the budget must be a finite number of simulated seconds > 0"},
      {"sa", {}, 0, "the budget must be"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.algo + " " + c.expect);
    Settings s = make_settings(c.algo, c.budget);
    s.options = c.options;
    try {
      run_optimisation(p, ev, s, dir, false);
      ADD_FAILURE() << "accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(c.expect), std::string::npos) << e.what();
    }
  }
  Settings s = make_settings("sa", 100);
  s.initial = {0.5, 0.5};
  EXPECT_NE(message_of([&] { run_optimisation(p, ev, s, dir, false); }).find("initial point has 2 genes"),
            std::string::npos);
  s.initial = {0.5, 0.5, 1.5, 0.5};
  EXPECT_NE(
      message_of([&] { run_optimisation(p, ev, s, dir, false); }).find("gene 2 of the initial point (1.5)"),
      std::string::npos);
  s.initial.clear();
  s.meta_json = "[1, 2]";
  EXPECT_NE(
      message_of([&] { run_optimisation(p, ev, s, dir, false); }).find("meta_json must be a JSON object"),
      std::string::npos);
  EXPECT_EQ(*calls, 0) << "a refused run evaluated something";
  EXPECT_FALSE(fs::exists(dir / "checkpoint"));
  fs::remove_all(dir);
}

TEST(OptimDriver, ResumeRefusesAnotherRunsCheckpoint) {
  const Problem p = sphere(4);
  const fs::path dir = fresh_dir("identity");
  SerialEvaluator ev(p);
  run_optimisation(p, ev, make_settings("ga", 300 * 20.0), dir, false);
  EXPECT_NE(message_of([&] {
              run_optimisation(p, ev, make_settings("ga", 300 * 20.0), dir, false);
            }).find("already holds a checkpoint"),
            std::string::npos);
  EXPECT_NE(message_of([&] {
              run_optimisation(p, ev, make_settings("ga", 300 * 20.0, 2), dir, true);
            }).find("the checkpoint's seed is 1, this run's is 2"),
            std::string::npos);
  Settings other = make_settings("ga", 300 * 20.0);
  other.options = {{"pm", "0.1"}};
  EXPECT_NE(message_of([&] { run_optimisation(p, ev, other, dir, true); }).find("options"),
            std::string::npos);
  EXPECT_NE(
      message_of([&] { run_optimisation(p, ev, make_settings("sa", 300 * 20.0), dir, true); }).find("algo"),
      std::string::npos);
  const Problem q = sphere(4, 20, "other");
  SerialEvaluator evq(q);
  EXPECT_NE(message_of([&] {
              run_optimisation(q, evq, make_settings("ga", 300 * 20.0), dir, true);
            }).find("problem"),
            std::string::npos);
  const fs::path empty = fresh_dir("empty");
  EXPECT_NE(message_of([&] {
              run_optimisation(p, ev, make_settings("ga", 1), empty, true);
            }).find("no checkpoint to resume from"),
            std::string::npos);
  fs::remove_all(empty);
  // the same settings with a larger budget continue it; equal to a run made with that budget from the start
  run_optimisation(p, ev, make_settings("ga", 600 * 20.0), dir, true);
  const fs::path ref = fresh_dir("identity_ref");
  run_optimisation(p, ev, make_settings("ga", 600 * 20.0), ref, false);
  EXPECT_EQ(slurp(dir / "log.csv"), slurp(ref / "log.csv"));
  EXPECT_EQ(slurp(dir / "best.json"), slurp(ref / "best.json"));
  fs::remove_all(dir);
  fs::remove_all(ref);
}

TEST(OptimDriver, OneOrTwoWorkerProcessesGiveIdenticalFiles) {
  const Problem p = rastrigin(5);
  for (const std::string algo : {"ga", "cmaes", "random", "pagmo:de", "pagmo:pso_gen"}) {
    SCOPED_TRACE(algo);
    Settings s = make_settings(algo, 400 * 20.0, 3);
    if (algo == "random") s.options = {{"batch", "6"}};
    const fs::path d1 = fresh_dir("jobs1_" + std::to_string(algo.size()));
    const fs::path d2 = fresh_dir("jobs2_" + std::to_string(algo.size()));
    auto e1 = make_local_evaluator(p, 1);
    auto e2 = make_local_evaluator(p, 2);
    const RunResult r1 = run_optimisation(p, *e1, s, d1, false);
    const RunResult r2 = run_optimisation(p, *e2, s, d2, false);
    EXPECT_EQ(r1.evaluations, r2.evaluations);
    EXPECT_EQ(slurp(d1 / "log.csv"), slurp(d2 / "log.csv"));
    EXPECT_EQ(slurp(d1 / "best.json"), slurp(d2 / "best.json"));
    // pagmo's cmaes and xnes serialise a scratch vector they never initialise, so for pagmo algorithms the
    // checkpoints are compared without pagmo's archive; ours must match byte for byte
    json c1 = json::parse(slurp(d1 / "checkpoint")), c2 = json::parse(slurp(d2 / "checkpoint"));
    if (algo == "ga" || algo == "random") EXPECT_EQ(c1.at("pagmo"), c2.at("pagmo"));
    for (const char* k : {"pagmo", "pagmo_check"}) {  // the check is the archive's hash
      c1.erase(k);
      c2.erase(k);
    }
    EXPECT_EQ(c1, c2);
    if (!HasFailure()) {
      fs::remove_all(d1);
      fs::remove_all(d2);
    }
  }
}

TEST(OptimDriver, ASeedGivesOneRunAndAnotherSeedAnother) {
  const Problem p = sphere(5);
  const fs::path a = fresh_dir("seed_a"), b = fresh_dir("seed_b"), c = fresh_dir("seed_c");
  SerialEvaluator ev(p);
  run_optimisation(p, ev, make_settings("sa", 200 * 20.0, 8), a, false);
  run_optimisation(p, ev, make_settings("sa", 200 * 20.0, 8), b, false);
  run_optimisation(p, ev, make_settings("sa", 200 * 20.0, 9), c, false);
  EXPECT_EQ(slurp(a / "best.json"), slurp(b / "best.json"));
  EXPECT_NE(slurp(a / "log.csv"), slurp(c / "log.csv"));
  for (const auto& d : {a, b, c}) fs::remove_all(d);
}

TEST(OptimDriver, LogRowsCountEvaluationsTimeAndTemperature) {
  const Problem p = sphere(3, 20);
  const fs::path dir = fresh_dir("rows");
  SerialEvaluator ev(p);
  std::vector<Progress> seen;
  Settings s = make_settings("sa", 100 * 20.0);
  s.budget_stop = BudgetStop::step;  // whole levels (the cut of "exact" is OptimBudget's)
  const RunResult r = run_optimisation(p, ev, s, dir, false, [&](const Progress& g) { seen.push_back(g); });
  const auto rows = csv_rows(dir / "log.csv");
  ASSERT_EQ(rows.size(), 5u);  // the start point, then 4 levels of 25 evaluations
  ASSERT_EQ(seen.size(), 5u);
  EXPECT_EQ(slurp(dir / "log.csv").substr(0, 54), "step,evaluations,sim_seconds,best,current,temperature\n");
  EXPECT_EQ(rows[0].rfind("0,1,20,", 0), 0u) << rows[0];
  EXPECT_EQ(rows[0].back(), ',');  // no temperature before the first level
  for (std::size_t k = 1; k < rows.size(); ++k) {
    EXPECT_EQ(column(rows[k], 0), k);
    EXPECT_EQ(column(rows[k], 1), 1 + 25 * k);
    EXPECT_EQ(column(rows[k], 2), 20.0 * (1 + 25 * k));
    EXPECT_EQ(column(rows[k], 5), boltzmann_temperature(0.022, k + 1));
    EXPECT_EQ(seen[k].temperature.value(), boltzmann_temperature(0.022, k + 1));
    EXPECT_EQ(seen[k].fraction, std::min(1.0, 20.0 * (1 + 25 * k) / 2000.0));
  }
  EXPECT_EQ(seen.back().fraction, 1.0);
  EXPECT_EQ(r.evaluations, 101u);
  fs::remove_all(dir);
}

namespace {

// a run's files, for comparing an interrupted-and-resumed run with an uninterrupted one
struct Outcome {
  std::string log, best;
};

Outcome outcome(const fs::path& d) {
  return {slurp(d / "log.csv"), slurp(d / "best.json")};
}

// the problem of the kill tests: Rastrigin that also burns CPU like a (very short) simulation
Problem slow_rastrigin() {
  Problem p = rastrigin(5);
  auto f = p.fitness;
  p.fitness = [f](const Genes& x) {
    spin(150);
    return f(x);
  };
  return p;
}

std::uint64_t checkpoint_step(const fs::path& dir) {
  const std::string t = slurp(dir / "checkpoint");
  const auto at = t.find("\"step\":");
  if (at == std::string::npos) return 0;
  return std::stoull(t.substr(at + 7));
}

// fork a child that runs (or resumes) the driver; SIGKILL it once its checkpoint reaches `kill_after`
// steps plus a random delay. Returns true if it was killed, false if it finished first.
bool run_and_kill(const Problem& p, const Settings& s, const fs::path& dir, bool resume,
                  std::uint64_t kill_after, int delay_us, unsigned jobs) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    int code = 0;
    try {
      auto ev = make_local_evaluator(p, jobs);
      run_optimisation(p, *ev, s, dir, resume);
    } catch (...) {
      code = 3;
    }
    ::_exit(code);
  }
  bool killed = false;
  for (;;) {
    int st = 0;
    if (::waitpid(pid, &st, WNOHANG) == pid) {
      EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << "the driver child failed";
      return false;
    }
    if (fs::exists(dir / "checkpoint") && checkpoint_step(dir) >= kill_after) {
      ::usleep(static_cast<useconds_t>(delay_us));
      ::kill(pid, SIGKILL);
      killed = true;
      break;
    }
    ::usleep(300);
  }
  int st = 0;
  ::waitpid(pid, &st, 0);
  return killed && WIFSIGNALED(st);
}

}  // namespace

TEST(OptimDriver, KilledAndResumedRunsEndExactlyLikeUninterruptedOnes) {
  const Problem p = slow_rastrigin();
  // the kill moments are random: print the seed so a failure can be replayed
  const std::uint64_t seed = std::random_device{}();
  SCOPED_TRACE("kill-moment seed " + std::to_string(seed));
  modloco::Rng rng(seed);
  struct Case {
    std::string algo;
    double budget;
    unsigned jobs;
  };
  // ga: population and GA stream; sa: temperature, level and current point; cmaes: covariance and pagmo's
  // generator, with prefetching; random: one stream per module
  for (const Case& c : {Case{"ga", 1500 * 20.0, 2}, Case{"sa", 500 * 20.0, 1}, Case{"cmaes", 600 * 20.0, 2},
                        Case{"random", 150 * 20.0, 1}}) {
    SCOPED_TRACE(c.algo);
    Settings s = make_settings(c.algo, c.budget, 5);
    Problem q = p;
    q.blocks = {{0, 1}, {2}, {3, 4}};
    const fs::path ref = fresh_dir("kill_ref_" + c.algo);
    {
      SerialEvaluator ev(q);
      run_optimisation(q, ev, s, ref, false);
    }
    const std::uint64_t total = std::stoull(json::parse(slurp(ref / "best.json")).at("steps").dump());
    const fs::path dir = fresh_dir("kill_" + c.algo);
    // first kill somewhere in the first half, then resume in a new child and kill again later
    const std::uint64_t k1 = 1 + rng.below(std::max<std::uint64_t>(1, total / 2));
    const std::uint64_t k2 = k1 + 1 + rng.below(std::max<std::uint64_t>(1, (total - k1) / 2));
    const bool killed1 = run_and_kill(q, s, dir, false, k1, static_cast<int>(rng.below(3000)), c.jobs);
    const bool killed2 = run_and_kill(q, s, dir, true, k2, static_cast<int>(rng.below(3000)), c.jobs);
    EXPECT_TRUE(killed1 || killed2) << "the runs finished before any kill: nothing was tested";
    // then finish in this process
    SerialEvaluator ev(q);
    const RunResult r = run_optimisation(q, ev, s, dir, true);
    EXPECT_TRUE(r.resumed);
    EXPECT_EQ(r.status, RunStatus::complete);
    const Outcome a = outcome(ref), b = outcome(dir);
    EXPECT_EQ(a.log, b.log);
    EXPECT_EQ(a.best, b.best);
    for (const auto& e : fs::directory_iterator(dir))
      EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << "left behind: " << e.path();
    fs::remove_all(ref);
    fs::remove_all(dir);
  }
}

TEST(OptimDriver, SigintStopsAfterTheStepAndResumeFinishesTheSameRun) {
  const Problem p = sphere(4);
  const Settings s = make_settings("ga", 800 * 20.0, 4);
  const fs::path ref = fresh_dir("int_ref"), dir = fresh_dir("int");
  SerialEvaluator ev(p);
  run_optimisation(p, ev, s, ref, false);

  struct sigaction before {};
  ::sigaction(SIGINT, nullptr, &before);
  const RunResult r = run_optimisation(p, ev, s, dir, false, [](const Progress& g) {
    if (g.step == 3) ::raise(SIGINT);
  });
  EXPECT_EQ(r.status, RunStatus::interrupted);
  EXPECT_EQ(r.steps, 3u);
  EXPECT_EQ(json::parse(slurp(dir / "best.json")).at("status"), "interrupted");
  struct sigaction after {};
  ::sigaction(SIGINT, nullptr, &after);
  EXPECT_EQ(after.sa_handler, before.sa_handler) << "the driver left its SIGINT handler installed";

  // SIGTERM too, from the resumed run, then a clean finish
  const RunResult r2 = run_optimisation(p, ev, s, dir, true, [](const Progress& g) {
    if (g.step == 6) ::raise(SIGTERM);
  });
  EXPECT_EQ(r2.status, RunStatus::interrupted);
  EXPECT_EQ(r2.steps, 6u);
  const RunResult r3 = run_optimisation(p, ev, s, dir, true);
  EXPECT_EQ(r3.status, RunStatus::complete);
  EXPECT_EQ(outcome(ref).log, outcome(dir).log);
  EXPECT_EQ(outcome(ref).best, outcome(dir).best);
  fs::remove_all(ref);
  fs::remove_all(dir);
}

TEST(OptimDriver, ResumingACompleteRunChangesNothing) {
  const Problem p = sphere(3);
  const fs::path dir = fresh_dir("again");
  SerialEvaluator ev(p);
  const Settings s = make_settings("random", 50 * 20.0);
  run_optimisation(p, ev, s, dir, false);
  const Outcome a = outcome(dir);
  const RunResult r = run_optimisation(p, ev, s, dir, true);
  EXPECT_EQ(r.status, RunStatus::complete);
  EXPECT_EQ(a.log, outcome(dir).log);
  EXPECT_EQ(a.best, outcome(dir).best);
  fs::remove_all(dir);
}

TEST(OptimDriver, AnInitialPointIsTheFirstIndividual) {
  const Problem p = sphere(4);
  const fs::path dir = fresh_dir("initial");
  SerialEvaluator ev(p);
  Settings s = make_settings("random", 1 * 20.0);
  s.initial.clear();
  for (std::size_t i = 0; i < 4; ++i) s.initial.push_back(centre(i, 4));  // the optimum itself
  const RunResult r = run_optimisation(p, ev, s, dir, false);
  EXPECT_EQ(r.best.fitness, 0.0);
  EXPECT_EQ(r.best_genes, s.initial);
  EXPECT_EQ(r.best.info, "close");
  EXPECT_EQ(r.best_at_evaluation, 1u);
  fs::remove_all(dir);
}

TEST(OptimBudget, ParsesSecondsMinutesHoursDays) {
  EXPECT_EQ(parse_budget("600s"), 600);
  EXPECT_EQ(parse_budget("90m"), 5400);
  EXPECT_EQ(parse_budget("5h"), 18000);
  EXPECT_EQ(parse_budget("2d"), 172800);
  EXPECT_EQ(parse_budget("600"), 600);
  EXPECT_EQ(parse_budget("1.5h"), 5400);
  EXPECT_EQ(parse_budget(" 20s "), 20);
  for (const char* bad : {"", "h", "5x", "-5h", "0", "0s", "5 h", "5hh", "inf", "nan", "1e400s", "five"}) {
    SCOPED_TRACE(bad);
    try {
      parse_budget(bad);
      ADD_FAILURE() << "accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("budget '" + std::string(bad) + "'"), std::string::npos)
          << e.what();
      EXPECT_NE(std::string(e.what()).find("600s, 90m, 5h, 2d"), std::string::npos);
    }
  }
  EXPECT_EQ(format_duration(37), "37 s");
  EXPECT_EQ(format_duration(7500), "2 h 05 min");
}

// progress.png's y axis says what the fitness is and in which unit (it said only "fitness"); the gait problem
// names its distance and the evaluation time
TEST(OptimDriver, ProgressFigureNamesTheFitnessUnit) {
  Problem p = sphere(3);
  p.fitness_label = "distance covered in 20 s (m)";
  const fs::path dir = fresh_dir("progress_label");
  SerialEvaluator ev(p);
  run_optimisation(p, ev, make_settings("random", 5 * p.sim_seconds), dir, false);
  const std::string gp = slurp(dir / "progress.gp");
  EXPECT_NE(gp.find("set ylabel 'distance covered in 20 s (m)'\n"), std::string::npos);
  // the best so far ends at the largest value and the last time: both inside the frame, not on its border
  if (plot_test::have_gnuplot()) {
    const auto panels = plot_test::panel_ranges(dir, plot_test::png_body(gp));
    ASSERT_EQ(panels.size(), 1u);
    EXPECT_LT(panels[0].y_min, panels[0].data_y_min);
    EXPECT_GT(panels[0].y_max, panels[0].data_y_max);
    EXPECT_GT(panels[0].x_max, panels[0].data_x_max);
  }
  fs::remove_all(dir);
}

// issue 22, item 17: under the budget stop "step" the initial population is evaluated whole, so a budget below it
// is overshot; the caller is told before the first evaluation, with the least the run will spend, and the run is
// otherwise unchanged. Under "exact" the note says the run ends inside the population.
TEST(OptimBudget, ABudgetBelowOnePopulationIsNotedWithTheMinimum) {
  const Problem p = sphere(3);  // 20 simulated seconds an evaluation
  Settings s = make_settings("cmaes", 30);
  s.options["population"] = "8";
  {
    std::vector<std::string> exact_notes;
    s.note = [&](const std::string& what) { exact_notes.push_back(what); };
    const fs::path d = fresh_dir("budget_note_exact");
    SerialEvaluator e(p);
    run_optimisation(p, e, s, d, false);
    ASSERT_EQ(exact_notes.size(), 1u);
    EXPECT_NE(exact_notes[0].find("ends inside its initial population"), std::string::npos) << exact_notes[0];
    fs::remove_all(d);
  }
  s.budget_stop = BudgetStop::step;
  EXPECT_EQ(minimum_budget(p, s), 8 * 20.0);
  std::vector<std::string> notes;
  s.note = [&](const std::string& what) { notes.push_back(what); };
  const fs::path dir = fresh_dir("budget_note");
  SerialEvaluator ev(p);
  const RunResult r = run_optimisation(p, ev, s, dir, false);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_NE(notes[0].find("its 8 evaluations come first"), std::string::npos) << notes[0];
  EXPECT_NE(notes[0].find("about 2 min 40 s"), std::string::npos) << notes[0];
  EXPECT_NE(notes[0].find("160 s or more"), std::string::npos) << notes[0];
  EXPECT_EQ(r.sim_seconds, 160.0);  // the population alone, as before: the note changes no file
  // a budget of one population or more, and a resume, are not noted
  notes.clear();
  run_optimisation(p, ev, s, dir, true);
  fs::remove_all(dir);
  s.budget_seconds = 160;
  run_optimisation(p, ev, s, dir, false);
  EXPECT_TRUE(notes.empty());
  fs::remove_all(dir);
}

// issue 22, item 17: under the default budget stop ("exact") a run stops at the first candidate it would count once
// the budget is spent, inside the initial population or a generation; "step" keeps the rule of before (a step is
// never cut, the initial population is evaluated whole)
TEST(OptimBudget, AnExactBudgetStopsInsideTheFirstPopulationAndStepFinishesIt) {
  const Problem p = sphere(3);  // 20 simulated seconds an evaluation
  Settings s = make_settings("cmaes", 30);
  s.options["population"] = "8";
  EXPECT_EQ(s.budget_stop, BudgetStop::exact);
  const fs::path dir = fresh_dir("budget_exact");
  SerialEvaluator ev(p);
  const RunResult r = run_optimisation(p, ev, s, dir, false);
  EXPECT_TRUE(r.cut);
  EXPECT_EQ(r.evaluations, 2u);  // counted at 0 s and at 20 s; the third would start at 40 s > 30 s
  EXPECT_EQ(r.sim_seconds, 40.0);
  EXPECT_EQ(r.steps, 0u);
  const auto rows = csv_rows(dir / "log.csv");
  ASSERT_EQ(rows.size(), 1u);  // the cut's row: step 0, two evaluations
  EXPECT_EQ(column(rows[0], 1), 2.0);
  const json best = json::parse(slurp(dir / "best.json"));
  EXPECT_EQ(best.at("status"), "complete");
  EXPECT_EQ(best.at("sim_seconds").get<double>(), 40.0);
  EXPECT_EQ(best.at("fitness").get<double>(), r.best.fitness);
  fs::remove_all(dir);
  s.budget_stop = BudgetStop::step;
  const RunResult whole = run_optimisation(p, ev, s, dir, false);
  EXPECT_FALSE(whole.cut);
  EXPECT_EQ(whole.sim_seconds, 160.0);
  fs::remove_all(dir);
}

// A run cut by its budget and resumed with a larger one ends with the files of one run given the larger budget;
// resumed with its own budget it changes nothing; neither depends on the number of worker processes. For each way
// an algorithm meets the ledger: a batch per generation (ga), record and replay (cmaes), one candidate at a time
// (sa), and random search's draws.
TEST(OptimBudget, ACutRunResumedWithALargerBudgetEndsLikeOneRunGivenIt) {
  const Problem p = rastrigin(4);  // 20 simulated seconds an evaluation
  for (const std::string algo : {"ga", "cmaes", "sa", "random"}) {
    SCOPED_TRACE(algo);
    Settings s = make_settings(algo, 60 * 20.0, 3);
    if (algo == "ga") s.options = {{"population", "12"}, {"children", "8"}, {"parents", "4"}};
    if (algo == "random") s.options = {{"batch", "4"}};
    const fs::path ref = fresh_dir("cut_ref_" + algo), dir = fresh_dir("cut_" + algo),
                   two = fresh_dir("cut_two_" + algo);
    SerialEvaluator ev(p);
    run_optimisation(p, ev, s, ref, false);
    // the small budget: two evaluations into the last step of the reference run that has three or more
    const auto rows = csv_rows(ref / "log.csv");
    double small = -1;
    for (std::size_t k = 1; k < rows.size(); ++k)
      if (column(rows[k], 1) - column(rows[k - 1], 1) >= 3 && column(rows[k], 2) < s.budget_seconds)
        small = column(rows[k - 1], 2) + 1.5 * 20.0;
    ASSERT_GT(small, 0) << "no step of three evaluations";
    const double large = s.budget_seconds;
    s.budget_seconds = small;
    const RunResult cut = run_optimisation(p, ev, s, dir, false);
    EXPECT_TRUE(cut.cut);
    EXPECT_EQ(cut.sim_seconds, small + 10.0);  // the second evaluation of the step was the last counted
    {  // two workers: the same files
      auto ev2 = make_local_evaluator(p, 2);
      run_optimisation(p, *ev2, s, two, false);
      EXPECT_EQ(outcome(dir).log, outcome(two).log);
      EXPECT_EQ(outcome(dir).best, outcome(two).best);
      // the checkpoint's cut step too (pagmo's archive of cmaes holds uninitialised scratch: not compared)
      json c1 = json::parse(slurp(dir / "checkpoint")), c2 = json::parse(slurp(two / "checkpoint"));
      ASSERT_TRUE(c1.contains("partial"));
      EXPECT_EQ(c1.at("partial").size(), 2u);
      for (json* c : {&c1, &c2}) c->erase("pagmo"), c->erase("pagmo_check");
      EXPECT_EQ(c1, c2);
    }
    const Outcome at_cut = outcome(dir);
    const RunResult same = run_optimisation(p, ev, s, dir, true);
    EXPECT_TRUE(same.cut);
    EXPECT_EQ(at_cut.log, outcome(dir).log);
    EXPECT_EQ(at_cut.best, outcome(dir).best);
    s.budget_seconds = large;
    run_optimisation(p, ev, s, dir, true);
    // best.json records the budget it was given, which is the larger one in both
    EXPECT_EQ(outcome(ref).log, outcome(dir).log);
    EXPECT_EQ(outcome(ref).best, outcome(dir).best);
    fs::remove_all(ref);
    fs::remove_all(dir);
    fs::remove_all(two);
  }
}

TEST(OptimBudget, ARunResumesOnlyUnderTheBudgetStopItStartedWith) {
  const Problem p = sphere(3);
  Settings s = make_settings("random", 10 * 20.0 + 1);
  const fs::path dir = fresh_dir("budget_rule");
  SerialEvaluator ev(p);
  run_optimisation(p, ev, s, dir, false);
  s.budget_stop = BudgetStop::step;
  s.budget_seconds *= 2;
  EXPECT_NE(message_of([&] { run_optimisation(p, ev, s, dir, true); }).find("budget_stop"), std::string::npos);
  fs::remove_all(dir);
  run_optimisation(p, ev, s, dir, false);
  s.budget_stop = BudgetStop::exact;
  EXPECT_NE(message_of([&] { run_optimisation(p, ev, s, dir, true); }).find("budget_stop"), std::string::npos);
  fs::remove_all(dir);
  EXPECT_EQ(parse_budget_stop("exact"), BudgetStop::exact);
  EXPECT_EQ(parse_budget_stop("step"), BudgetStop::step);
  EXPECT_THROW(parse_budget_stop("soon"), std::invalid_argument);
}
