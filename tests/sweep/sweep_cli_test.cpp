// `modloco sweep` as a user runs it: resume after a cut line or a real SIGKILL, --jobs 2 against --jobs 1,
// two MPI ranks against one process, a lost worker, and bad input refused with exit code 2.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "cli/cli_run.hpp"
#include "sweep/sweep_outputs.hpp"
#include "modloco/sweep.hpp"


namespace fs = std::filesystem;
using modloco::test::expect_same_outputs;
using modloco::test::lines_of;
using modloco::test::results_by_run;

namespace {

const std::string kTiny = std::string(MODLOCO_SOURCE_DIR) + "/data/sweeps/tiny.toml";

struct Result {
  int code = -1;
  std::string output;
};

Result run_shell(const std::string& cmd) {
  Result r;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  std::size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

Result cli(const std::string& args) {
  return run_shell(std::string(MODLOCO_CLI) + " " + args);
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

fs::path scratch(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("modloco_sweep_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d.parent_path());
  return d;
}

std::string sweep_args(const std::string& config, const fs::path& out, const std::string& extra = "") {
  return "sweep --config " + config + " --out " + out.string() + " " + extra;
}

// the uninterrupted single-process sweep of tiny.toml, made once per test process
const fs::path& reference() {
  static const fs::path ref = [] {
    fs::path d = scratch("reference");
    const Result r = cli(sweep_args(kTiny, d, "--jobs 1"));
    EXPECT_EQ(r.code, 0) << r.output;
    return d;
  }();
  return ref;
}

std::string environ_of(pid_t pid) {
  return slurp("/proc/" + std::to_string(pid) + "/environ");
}

std::string find_mpirun() {
  for (const char* dir : {"/usr/bin", "/usr/local/bin", "/bin"}) {
    const fs::path p = fs::path(dir) / "mpirun";
    if (fs::exists(p)) return p.string();
  }
  return {};
}

// root in CI: OpenMPI refuses root unless told, and two ranks may exceed the cores it counts
std::string mpirun_prefix(const std::string& mpirun, int np) {
  return mpirun + " --allow-run-as-root --oversubscribe -np " + std::to_string(np) + " ";
}

}  // namespace

TEST(SweepCli, RunsTheTinyPresetWithAllItsFiles) {
  const fs::path& d = reference();
  const modloco::SweepDesign design = modloco::load_sweep(kTiny);
  for (const char* f : {"sweep.json", "sweep.toml", "runs.jsonl", "aggregate.csv"})
    EXPECT_TRUE(fs::exists(d / f)) << f;
  EXPECT_EQ(lines_of(slurp(d / "runs.jsonl")).size(), design.runs());
  EXPECT_EQ(lines_of(slurp(d / "aggregate.csv")).size(), design.settings() + 1);
  // one figure per d_max, as Figs 2.1 and 2.2
  for (const char* f : {"fig_d_max_cm_0.24", "fig_d_max_cm_0.5"})
    for (const char* ext : {".dat", ".gp", ".png", ".svg"})
      EXPECT_TRUE(fs::exists(d / (std::string(f) + ext))) << f << ext;
  // some docking happened, or the test would not tell settings apart
  EXPECT_NE(slurp(d / "runs.jsonl").find("\"docks\":1"), std::string::npos);
  // a rerun of a finished sweep does nothing and changes nothing
  const std::string before = slurp(d / "runs.jsonl");
  const Result again = cli(sweep_args(kTiny, d, "--jobs 1"));
  EXPECT_EQ(again.code, 0) << again.output;
  EXPECT_NE(again.output.find(std::to_string(design.runs()) + " already recorded, 0 to do"),
            std::string::npos)
      << again.output;
  EXPECT_EQ(slurp(d / "runs.jsonl"), before);
}

// a key below each panel put its title (the curves' parameter) over the x label: now one key, titled, in a
// column right of the last panel, drawn once per terminal (PNG, then SVG)
TEST(SweepCli, FiguresHaveOneTitledKeyBesideThePanels) {
  const std::string gp = slurp(reference() / "fig_d_max_cm_0.24.gp");
  EXPECT_EQ(gp.find("set key below"), std::string::npos) << gp;
  std::size_t keys = 0;
  for (std::size_t at = 0; (at = gp.find("set key at screen", at)) != std::string::npos; ++at) {
    ++keys;
    const std::string line = gp.substr(at, gp.find('\n', at) - at);
    EXPECT_NE(line.find("vertical"), std::string::npos) << line;
    EXPECT_NE(line.find("title 'dock.l_max_cm'"), std::string::npos) << line;
  }
  EXPECT_EQ(keys, 2u);
  // the panels before the last have none
  EXPECT_LT(gp.find("unset key"), gp.find("\nplot "));
}

TEST(SweepCli, ResumeAfterACutLineRedoesExactlyTheMissingRuns) {
  const fs::path& ref = reference();
  const fs::path d = scratch("resume");
  fs::copy(ref, d, fs::copy_options::recursive);
  fs::remove(d / "aggregate.csv");
  const auto lines = lines_of(slurp(d / "runs.jsonl"));
  const std::size_t keep = lines.size() / 2;
  std::string cut;
  for (std::size_t i = 0; i < keep; ++i) cut += lines[i] + "\n";
  cut += lines[keep].substr(0, lines[keep].size() / 2);  // the line in flight when the kill came
  write(d / "runs.jsonl", cut);
  std::set<std::uint64_t> missing;
  for (std::size_t i = keep; i < lines.size(); ++i)
    missing.insert(nlohmann::json::parse(lines[i]).at("run").get<std::uint64_t>());

  const Result r = cli(sweep_args(kTiny, d, "--jobs 1"));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("line " + std::to_string(keep + 1) + " dropped"), std::string::npos) << r.output;
  EXPECT_NE(
      r.output.find(std::to_string(keep) + " already recorded, " + std::to_string(missing.size()) + " to do"),
      std::string::npos)
      << r.output;
  const auto after = lines_of(slurp(d / "runs.jsonl"));
  ASSERT_EQ(after.size(), lines.size());
  for (std::size_t i = 0; i < keep; ++i) EXPECT_EQ(after[i], lines[i]) << "kept line " << i << " changed";
  std::set<std::uint64_t> redone;
  for (std::size_t i = keep; i < after.size(); ++i)
    redone.insert(nlohmann::json::parse(after[i]).at("run").get<std::uint64_t>());
  EXPECT_EQ(redone, missing);
  expect_same_outputs(ref, d);
}

TEST(SweepCli, TwoLocalJobsGiveTheOutputsOfOne) {
  const fs::path& ref = reference();
  const fs::path d = scratch("jobs2");
  const Result r = cli(sweep_args(kTiny, d, "--jobs 2"));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("on 2 local worker processes"), std::string::npos) << r.output;
  expect_same_outputs(ref, d);
}

TEST(SweepCli, TwoMpiRanksGiveTheOutputsOfOneProcess) {
  const std::string mpirun = find_mpirun();
  if (mpirun.empty()) GTEST_SKIP() << "mpirun not installed (Debian: openmpi-bin)";
  ASSERT_TRUE(modloco::MpiSession::available()) << "mpirun is installed but modloco was built without MPI";
  const fs::path& ref = reference();
  const fs::path d = scratch("mpi2");
  const Result r = run_shell(mpirun_prefix(mpirun, 2) + MODLOCO_CLI + " " + sweep_args(kTiny, d));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("2 slots over 2 MPI ranks"), std::string::npos) << r.output;
  expect_same_outputs(ref, d);
  // the runs really were spread: both ranks' children appear as workers
  const std::string runs = slurp(d / "runs.jsonl");
  EXPECT_NE(runs.find("\"worker\":\"rank 1 "), std::string::npos) << "rank 1 ran nothing";
  // a mismatching sweep into that folder is refused by the master and every rank ends
  std::string other = slurp(kTiny);
  other.replace(other.find("seed = 7"), 8, "seed = 8");
  write(d.parent_path() / "mpi_other.toml", other);
  const Result bad = run_shell(mpirun_prefix(mpirun, 2) + MODLOCO_CLI + " " +
                               sweep_args((d.parent_path() / "mpi_other.toml").string(), d));
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("seed 7 there, 8 here"), std::string::npos) << bad.output;
}

TEST(SweepCli, SigkillAtRandomMomentsThenResumeGivesTheSameOutputs) {
  const fs::path& ref = reference();
  // how long an uninterrupted sweep takes, so that the kills land anywhere in it
  const fs::path timing = scratch("timing");
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(cli(sweep_args(kTiny, timing, "--jobs 2 --no-plot")).code, 0);
  const double full = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::random_device rd;
  const unsigned seed = rd();
  std::mt19937 g(seed);
  const fs::path d = scratch("killed");
  const std::size_t runs = modloco::load_sweep(kTiny).runs();
  int kills = 0;
  std::string trace;
  // each kill lands at a uniform moment of the work that is left; a sweep that ends before its kill (the
  // machine got faster) is started afresh, so the final folder has been killed at least once
  for (int round = 0; round < 12 && kills < 3; ++round) {
    const std::size_t done = fs::exists(d / "runs.jsonl") ? lines_of(slurp(d / "runs.jsonl")).size() : 0;
    if (done >= runs && kills > 0) break;
    const double left = full * static_cast<double>(runs - std::min(done, runs)) / static_cast<double>(runs);
    const double delay = std::uniform_real_distribution<double>(0.0, std::max(left, 0.05))(g);
    const pid_t pid = modloco::test::spawn_logged({MODLOCO_CLI, "sweep", "--config", kTiny, "--out", d.string(), "--jobs", "2"},
                            d.parent_path() / "killed.log");
    ASSERT_GT(pid, 0);
    std::this_thread::sleep_for(std::chrono::duration<double>(delay));
    const int sent = ::kill(pid, SIGKILL);
    const int code = modloco::test::wait_exit_code(pid);
    trace += " " + std::to_string(delay) + (code == 128 + SIGKILL ? "s:killed" : "s:finished");
    if (sent == 0 && code == 128 + SIGKILL) {
      ++kills;
    } else if (kills == 0) {
      fs::remove_all(d);
    }
  }
  SCOPED_TRACE("SIGKILL after" + trace + " (seed " + std::to_string(seed) + ")");
  // the workers die with their parent (PR_SET_PDEATHSIG); give them a moment
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const Result r = cli(sweep_args(kTiny, d, "--jobs 2"));
  ASSERT_EQ(r.code, 0) << r.output << "\n(kill seed " << seed << ")";
  EXPECT_GT(kills, 0) << "no kill landed while the sweep ran";
  expect_same_outputs(ref, d);
  EXPECT_EQ(lines_of(slurp(d / "runs.jsonl")).size(), runs);
}

TEST(SweepCli, ALostWorkerIsNamedAndTheRerunResumes) {
  // two long-ish runs, so a worker can be killed in the middle of one
  const fs::path cfg = scratch("long") / "long.toml";
  write(cfg,
        "[sweep]\ncommand = \"assemble\"\nseed = 3\nrepetitions = 2\n[base]\nassembly.modules = 5\n"
        "assembly.time = 20.0\nworld.arena_radius = 0.15\n");
  const fs::path d = scratch("lost");
  const pid_t pid =
      modloco::test::spawn_logged({MODLOCO_CLI, "sweep", "--config", cfg.string(), "--out", d.string(), "--jobs", "2"},
            d.parent_path() / "lost.log");
  ASSERT_GT(pid, 0);
  pid_t victim = -1;
  for (int i = 0; i < 2000 && victim < 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    const auto kids = modloco::test::descendants(pid);
    if (kids.size() == 2) victim = kids.front().pid;
  }
  ASSERT_GT(victim, 0) << "no worker process appeared";
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_EQ(::kill(victim, SIGKILL), 0);
  const int code = modloco::test::wait_exit_code(pid);
  const std::string log = slurp(d.parent_path() / "lost.log");
  EXPECT_EQ(code, 1) << log;
  EXPECT_NE(log.find("lost on"), std::string::npos) << log;
  EXPECT_NE(log.find("pid " + std::to_string(victim) + ": worker process killed by signal 9"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("rerun the same command to resume"), std::string::npos) << log;
  EXPECT_EQ(lines_of(slurp(d / "runs.jsonl")).size(), 1u)
      << "the other run should have finished and been kept";
  const Result r = cli(sweep_args(cfg.string(), d, "--jobs 2 --no-plot"));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("1 already recorded, 1 to do"), std::string::npos) << r.output;
  EXPECT_EQ(lines_of(slurp(d / "runs.jsonl")).size(), 2u);
}

TEST(SweepCli, ALostMpiWorkerIsNamed) {
  const std::string mpirun = find_mpirun();
  if (mpirun.empty()) GTEST_SKIP() << "mpirun not installed (Debian: openmpi-bin)";
  ASSERT_TRUE(modloco::MpiSession::available()) << "mpirun is installed but modloco was built without MPI";
  const fs::path cfg = scratch("mpilong") / "long.toml";
  write(cfg,
        "[sweep]\ncommand = \"assemble\"\nseed = 3\nrepetitions = 2\n[base]\nassembly.modules = 5\n"
        "assembly.time = 20.0\nworld.arena_radius = 0.15\n");
  const fs::path d = scratch("mpilost");
  const pid_t pid = modloco::test::spawn_logged({mpirun, "--allow-run-as-root", "--oversubscribe", "-np", "2", MODLOCO_CLI, "sweep",
                           "--config", cfg.string(), "--out", d.string(), "--no-plot"},
                          d.parent_path() / "mpilost.log");
  ASSERT_GT(pid, 0);
  // the task child of rank 1: a modloco whose parent is the modloco with OMPI_COMM_WORLD_RANK=1
  pid_t victim = -1;
  for (int i = 0; i < 3000 && victim < 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    for (const auto& q : modloco::test::descendants(pid))
      if (q.comm == "modloco" && environ_of(q.ppid).find("OMPI_COMM_WORLD_RANK=1") != std::string::npos &&
          environ_of(q.pid).find("OMPI_COMM_WORLD_RANK=1") != std::string::npos)
        victim = q.pid;
  }
  ASSERT_GT(victim, 0) << "no task process of rank 1 appeared";
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  ASSERT_EQ(::kill(victim, SIGKILL), 0);
  const int code = modloco::test::wait_exit_code(pid);
  const std::string log = slurp(d.parent_path() / "mpilost.log");
  EXPECT_NE(code, 0) << log;
  EXPECT_NE(log.find("lost on rank 1 "), std::string::npos) << log;
  EXPECT_NE(log.find("killed by signal 9"), std::string::npos) << log;
  const Result r =
      run_shell(mpirun_prefix(mpirun, 2) + MODLOCO_CLI + " " + sweep_args(cfg.string(), d, "--no-plot"));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("1 already recorded, 1 to do"), std::string::npos) << r.output;
}

TEST(SweepCli, BadInputIsRefusedWithExitCode2) {
  const fs::path dir = scratch("bad");
  const std::string head = "[sweep]\ncommand = \"assemble\"\nseed = 1\nrepetitions = 1\n";
  struct Case {
    std::string doc, says;
  };
  const std::vector<Case> cases = {
      {head + "[vary]\ndock.l_max_cm = [0.2, -1]\n", "bad.toml:6: dock.l_max_cm: value -1.0 out of range"},
      {head + "[vary\n", "TOML syntax"},
      {head + "[vary]\ndock.lmax_cm = [0.2]\n", "did you mean 'dock.l_max_cm'"},
      {"[sweep]\ncommand = \"fly\"\nrepetitions = 1\n", "unknown command 'fly'"},
  };
  for (const auto& c : cases) {
    write(dir / "bad.toml", c.doc);
    const fs::path out = dir / "out";
    fs::remove_all(out);
    const Result r = cli("sweep --config " + (dir / "bad.toml").string() + " --out " + out.string());
    EXPECT_EQ(r.code, 2) << c.doc << "\n" << r.output;
    EXPECT_NE(r.output.find(c.says), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out)) << "a refused sweep made its folder";
  }
  Result r = cli("sweep --config " + (dir / "missing.toml").string() + " --out " + (dir / "o").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("cannot be read"), std::string::npos) << r.output;
  r = cli("sweep --config " + kTiny + " --out " + (dir / "o").string() + " --jobs 0");
  EXPECT_EQ(r.code, 2) << r.output;

  // another sweep's folder: refused, naming what differs; nothing in it changes
  const fs::path& ref = reference();
  const fs::path taken = scratch("taken");
  fs::copy(ref, taken, fs::copy_options::recursive);
  std::string other = slurp(kTiny);
  other.replace(other.find("repetitions = 2"), 15, "repetitions = 3");
  write(dir / "other.toml", other);
  const std::string before = slurp(taken / "runs.jsonl");
  r = cli(sweep_args((dir / "other.toml").string(), taken));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("repetitions 2 there, 3 here"), std::string::npos) << r.output;
  EXPECT_EQ(slurp(taken / "runs.jsonl"), before);
  // a folder that holds something else
  const fs::path busy = scratch("busy");
  write(busy / "notes.txt", "mine");
  r = cli(sweep_args(kTiny, busy));
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("not empty and holds no sweep"), std::string::npos) << r.output;
}
