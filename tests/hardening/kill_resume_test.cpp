// A few kill-anywhere trials for CI (bench/kill_trials.sh runs many more): `modloco optimise` killed with
// SIGKILL or interrupted with SIGINT at random moments and resumed ends with the bytes of an uninterrupted run,
// and `modloco sweep` interrupted with SIGINT says so, exits 1 and resumes to the same results. (The sweep's
// SIGKILL trials are in tests/sweep/sweep_cli_test.cpp.)
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <thread>

#include "cli/cli_run.hpp"

namespace fs = std::filesystem;

namespace {

using modloco::test::slurp;
const std::string kGroup = std::string(MODLOCO_SOURCE_DIR) + "/data/groups/chain4.json";
const std::string kTiny = std::string(MODLOCO_SOURCE_DIR) + "/data/sweeps/tiny.toml";

fs::path scratch(const std::string& name) { return modloco::test::scratch("modloco_kill", name); }

// a short batched optimisation on two workers: 4 candidates a step, 3.5 simulated seconds each
std::vector<std::string> optimise_argv(const fs::path& out, bool resume) {
  std::vector<std::string> a = {MODLOCO_CLI, "optimise", "--group", kGroup, "--algo", "random", "--option", "batch=4",
                                "--budget", "40s", "--seed", "4", "--jobs", "2",
                                "--set", "locomotion.settle=0.5", "--set", "locomotion.transition=0.5",
                                "--set", "locomotion.eval_time=2", "--set", "locomotion.pretest_cycles=3",
                                "--out", out.string()};
  if (resume) a.push_back("--resume");
  return a;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

struct Reference {
  fs::path dir;
  double wall = 0;
};

const Reference& optimise_reference() {
  static const Reference ref = [] {
    Reference r{scratch("opt_reference")};
    const auto t0 = std::chrono::steady_clock::now();
    const pid_t pid = modloco::test::spawn_logged(optimise_argv(r.dir, false), r.dir.string() + ".log");
    EXPECT_EQ(modloco::test::wait_exit_code(pid), 0) << slurp(r.dir.string() + ".log");
    r.wall = seconds_since(t0);
    return r;
  }();
  return ref;
}

// start, signal at uniform moments of the reference's duration, rerun until it finishes; the signals that landed
int signal_and_resume(int sig, const fs::path& dir, double full, std::mt19937& g, int max_hits, std::string& trace) {
  int hits = 0;
  for (int round = 0; round < 12; ++round) {
    const bool resume = fs::exists(dir / "checkpoint");
    const pid_t pid = modloco::test::spawn_logged(optimise_argv(dir, resume), dir.string() + ".log");
    if (pid <= 0) return -1;
    if (hits >= max_hits) {
      const int code = modloco::test::wait_exit_code(pid);
      trace += " final:" + std::to_string(code);
      return code == 0 ? hits : -1;
    }
    const double delay = std::uniform_real_distribution<double>(0.0, full)(g);
    std::this_thread::sleep_for(std::chrono::duration<double>(delay));
    ::kill(pid, sig);
    const int code = modloco::test::wait_exit_code(pid);
    trace += " " + std::to_string(delay).substr(0, 5) + "s:" + std::to_string(code);
    if (code == 0 && hits > 0) return hits;  // it had finished: the folder was killed before and resumed
    if (code == 0) {
      fs::remove_all(dir);  // finished before the signal: start afresh
      continue;
    }
    // SIGINT lets the step in flight finish and exits 1 (interrupted); SIGKILL ends it at once
    if (sig == SIGINT) EXPECT_TRUE(code == 1 || code == 128 + SIGINT) << code << "\n" << slurp(dir.string() + ".log");
    else EXPECT_EQ(code, 128 + SIGKILL);
    ++hits;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));  // its workers die with it
  }
  return -1;
}

void optimise_trials(int sig, int trials) {
  const Reference& ref = optimise_reference();
  ASSERT_TRUE(fs::exists(ref.dir / "best.json"));
  const unsigned seed = std::random_device{}();
  std::mt19937 g(seed);
  for (int t = 0; t < trials; ++t) {
    const fs::path dir = scratch("opt_trial");
    std::string trace;
    const int hits = signal_and_resume(sig, dir, ref.wall, g, 1 + t % 2, trace);
    SCOPED_TRACE("signal " + std::to_string(sig) + ", trial " + std::to_string(t) + ", seed " + std::to_string(seed) +
                 ":" + trace + "\n" + slurp(dir.string() + ".log"));
    ASSERT_GT(hits, 0) << "no signal landed while the run ran";
    EXPECT_EQ(slurp(dir / "log.csv"), slurp(ref.dir / "log.csv"));
    EXPECT_EQ(slurp(dir / "best.json"), slurp(ref.dir / "best.json"));
    fs::remove_all(dir);
  }
}

std::map<std::uint64_t, std::string> results_by_run(const fs::path& runs) {
  std::map<std::uint64_t, std::string> m;
  std::istringstream in(slurp(runs));
  for (std::string l; std::getline(in, l);) {
    const auto j = nlohmann::json::parse(l);
    m[j.at("run").get<std::uint64_t>()] = j.at("result").dump();
  }
  return m;
}

}  // namespace

TEST(KillAndResume, OptimiseKilledWithSigkillResumesToTheSameBytes) { optimise_trials(SIGKILL, 2); }

TEST(KillAndResume, OptimiseInterruptedWithSigintResumesToTheSameBytes) { optimise_trials(SIGINT, 2); }

TEST(KillAndResume, SweepInterruptedWithSigintNamesItAndResumesToTheSameResults) {
  const fs::path ref = scratch("sweep_reference");
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(modloco::test::run_cli("sweep --config " + kTiny + " --out " + ref.string() + " --jobs 2 --no-plot").code, 0);
  const double full = seconds_since(t0);
  const unsigned seed = std::random_device{}();
  std::mt19937 g(seed);
  const fs::path dir = scratch("sweep_sigint");
  std::string trace;
  bool landed = false;
  for (int round = 0; round < 10 && !landed; ++round) {
    fs::remove_all(dir);
    const pid_t pid = modloco::test::spawn_logged(
        {MODLOCO_CLI, "sweep", "--config", kTiny, "--out", dir.string(), "--jobs", "2", "--no-plot"}, dir.string() + ".log");
    ASSERT_GT(pid, 0);
    // after the sweep has announced itself (its handler is installed by then), at a uniform moment of the rest
    for (int i = 0; i < 400 && slurp(dir.string() + ".log").find("to do on") == std::string::npos; ++i)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    const double delay = std::uniform_real_distribution<double>(0.0, full * 0.8)(g);
    std::this_thread::sleep_for(std::chrono::duration<double>(delay));
    ::kill(pid, SIGINT);
    const int code = modloco::test::wait_exit_code(pid);
    trace += " " + std::to_string(delay).substr(0, 5) + "s:" + std::to_string(code);
    landed = code != 0;
    if (landed) {
      const std::string log = slurp(dir.string() + ".log");
      EXPECT_EQ(code, 1) << log;
      EXPECT_NE(log.find("modloco: sweep: interrupted"), std::string::npos) << log;
      EXPECT_NE(log.find("rerun the same command to resume"), std::string::npos) << log;
    }
  }
  SCOPED_TRACE("SIGINT after" + trace + " (seed " + std::to_string(seed) + ")");
  ASSERT_TRUE(landed) << "the sweep always finished before the signal";
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  const auto r = modloco::test::run_cli("sweep --config " + kTiny + " --out " + dir.string() + " --jobs 2 --no-plot");
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(slurp(dir / "aggregate.csv"), slurp(ref / "aggregate.csv"));
  EXPECT_EQ(results_by_run(dir / "runs.jsonl"), results_by_run(ref / "runs.jsonl"));
}
