// `mpirun -np 2 modloco optimise`: rank 0 runs the algorithm, rank 1 (and rank 0's own slot) evaluate; the
// log and the best gait are the bytes of a one-process run. An evaluation killed on rank 1 is named by the
// master, which exits non-zero, and `--resume` under mpirun finishes with the one-process bytes. Runs as
// root in CI with OpenMPI's documented flags (docs/sweeps.md).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <sstream>
#include <thread>

#include "cli/cli_run.hpp"
#include "modloco/sweep.hpp"


namespace fs = std::filesystem;
using modloco::test::slurp;

namespace {

const std::string kGroup = std::string(MODLOCO_SOURCE_DIR) + "/data/groups/chain4.json";
// random search, 2 candidates per step, short evaluations (2 s, or 4 s simulated for the kill test, so that
// an evaluation lives long enough to be caught): a few seconds of CPU in all
std::string args(const std::string& eval_time) {
  return "optimise --group " + kGroup +
         " --algo random --option batch=2 --seed 4 --set locomotion.settle=0.5"
         " --set locomotion.transition=0.5 --set locomotion.eval_time=" +
         eval_time;
}
const std::string kArgs = args("1");
const std::string kLongArgs = args("3");

fs::path scratch(const std::string& name) {
  return modloco::test::scratch("modloco_mpi_opt_test", name);
}

std::string find_mpirun() {
  for (const char* dir : {"/usr/bin", "/usr/local/bin", "/bin"})
    if (fs::exists(fs::path(dir) / "mpirun")) return (fs::path(dir) / "mpirun").string();
  return {};
}

// root in CI: OpenMPI refuses root unless told, and the ranks may exceed the cores it counts
std::string mpirun_prefix(const std::string& mpirun, int np) {
  return mpirun + " --allow-run-as-root --oversubscribe -np " + std::to_string(np) + " ";
}

modloco::test::CliResult shell(const std::string& cmd) {
  modloco::test::CliResult r;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

// the one-process run of `a` with a budget, made once per test process
const fs::path& reference(const std::string& a, const std::string& budget) {
  static std::map<std::string, fs::path> made;
  if (made.count(a + budget)) return made[a + budget];
  const fs::path d = scratch("serial-" + std::to_string(made.size()));
  const auto r = modloco::test::run_cli(a + " --budget " + budget + " --jobs 1 --out " + d.string());
  EXPECT_EQ(r.code, 0) << r.output;
  return made[a + budget] = d;
}

using modloco::test::descendants;

bool is_rank1(pid_t pid) {
  return slurp("/proc/" + std::to_string(pid) + "/environ").find("OMPI_COMM_WORLD_RANK=1") != std::string::npos;
}

}  // namespace

TEST(MpiOptimise, TwoRanksGiveTheBytesOfOneProcess) {
  const std::string mpirun = find_mpirun();
  if (mpirun.empty()) GTEST_SKIP() << "mpirun not installed (Debian: openmpi-bin)";
  ASSERT_TRUE(modloco::MpiSession::available()) << "mpirun is installed but modloco was built without MPI";
  const fs::path& ref = reference(kArgs, "10s");
  const fs::path d = scratch("mpi2");
  const auto r = shell(mpirun_prefix(mpirun, 2) + MODLOCO_CLI + " " + kArgs + " --budget 10s --out " + d.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("evaluating on 2 slots over 2 MPI ranks"), std::string::npos) << r.output;
  EXPECT_EQ(slurp(ref / "log.csv"), slurp(d / "log.csv"));
  EXPECT_EQ(slurp(ref / "best.json"), slurp(d / "best.json"));
  // and --jobs 2 in one process
  const fs::path j2 = scratch("jobs2");
  ASSERT_EQ(modloco::test::run_cli(kArgs + " --budget 10s --jobs 2 --out " + j2.string()).code, 0);
  EXPECT_EQ(slurp(ref / "best.json"), slurp(j2 / "best.json"));
}

TEST(MpiOptimise, AnEvaluationLostOnAWorkerRankIsNamedAndResumeFinishesTheRun) {
  const std::string mpirun = find_mpirun();
  if (mpirun.empty()) GTEST_SKIP() << "mpirun not installed (Debian: openmpi-bin)";
  ASSERT_TRUE(modloco::MpiSession::available()) << "mpirun is installed but modloco was built without MPI";
  const std::string budget = "24s";
  const fs::path& ref = reference(kLongArgs, budget);
  const fs::path d = scratch("lost");
  std::vector<std::string> argv = {mpirun, "--allow-run-as-root", "--oversubscribe", "-np", "2", MODLOCO_CLI};
  std::istringstream words(kLongArgs + " --budget " + budget + " --out " + d.string());
  for (std::string w; words >> w;) argv.push_back(w);
  const fs::path log = d.parent_path() / "lost.log";
  const pid_t pid = modloco::test::spawn_logged(argv, log);
  ASSERT_GT(pid, 0);
  // an evaluation on rank 1: a modloco whose parent is rank 1's modloco, after the first step is recorded
  pid_t victim = -1;
  for (int i = 0; i < 6000 && victim < 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    if (!fs::exists(d / "checkpoint")) continue;
    const auto ps = descendants(pid);
    for (const auto& q : ps)
      if (q.comm == "modloco" && is_rank1(q.pid))
        for (const auto& parent : ps)
          if (parent.pid == q.ppid && parent.comm == "modloco" && is_rank1(parent.pid)) victim = q.pid;
  }
  ASSERT_GT(victim, 0) << "no evaluation appeared on rank 1";
  ASSERT_EQ(::kill(victim, SIGKILL), 0);
  int st = 0;
  waitpid(pid, &st, 0);
  const std::string out = slurp(log);
  EXPECT_FALSE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << out;
  EXPECT_NE(out.find("was lost on rank 1 "), std::string::npos) << out;
  EXPECT_NE(out.find("pid " + std::to_string(victim) + ": worker process killed by signal 9"), std::string::npos)
      << out;
  EXPECT_NE(out.find("with --resume"), std::string::npos) << out;
  const auto r = shell(mpirun_prefix(mpirun, 2) + MODLOCO_CLI + " " + kLongArgs + " --budget " + budget +
                       " --resume --out " + d.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(slurp(ref / "log.csv"), slurp(d / "log.csv"));
  EXPECT_EQ(slurp(ref / "best.json"), slurp(d / "best.json"));
}
