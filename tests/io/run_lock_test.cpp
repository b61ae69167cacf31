// The run folder's lock: one process at a time, a dead owner's lock taken over, released at the end; and the
// commands that write run folders (optimise, sweep) refusing a folder in use.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <optional>
#include <string>

#include "cli/cli_run.hpp"
#include "modloco/run_lock.hpp"

using namespace modloco;
namespace fs = std::filesystem;

namespace {

// a child process that takes the lock of `dir` and holds it until the parent closes the pipe
class Holder {
 public:
  explicit Holder(const fs::path& dir, bool release_at_end = true) {
    int up[2], down[2];
    EXPECT_EQ(::pipe(up), 0);
    EXPECT_EQ(::pipe(down), 0);
    pid_ = ::fork();
    if (pid_ == 0) {
      ::close(up[0]);
      ::close(down[1]);
      char c = 'n';
      try {
        std::optional<RunLock> lock;
        lock.emplace(dir, "test holder");
        c = 'y';
        (void)!::write(up[1], &c, 1);
        (void)!::read(down[0], &c, 1);  // returns when the parent closes its end
        if (!release_at_end) ::_exit(0);  // as if killed: no destructor, the file stays
      } catch (...) {
        (void)!::write(up[1], &c, 1);
      }
      ::_exit(0);
    }
    ::close(up[1]);
    ::close(down[0]);
    down_ = down[1];
    char c = 'n';
    EXPECT_EQ(::read(up[0], &c, 1), 1);
    ::close(up[0]);
    EXPECT_EQ(c, 'y') << "the child could not take the lock";
  }
  ~Holder() { end(); }
  void end() {
    if (down_ < 0) return;
    ::close(down_);
    down_ = -1;
    int st = 0;
    ::waitpid(pid_, &st, 0);
  }
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
  int down_ = -1;
};

fs::path fresh(const std::string& name) {
  const fs::path d = modloco::test::scratch("RunLock", name);
  fs::create_directories(d);
  return d;
}

// whether another process can lock `dir`'s lock file, asked of the kernel directly (a forked child's copy of
// this process's table of its own locks would answer for the kernel otherwise)
bool another_process_can_lock(const fs::path& dir) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open((dir / ".lock").c_str(), O_RDWR);
    struct flock fl {};
    fl.l_type = F_WRLCK;
    fl.l_whence = SEEK_SET;
    ::_exit(fd >= 0 && ::fcntl(fd, F_SETLK, &fl) == 0 ? 0 : 1);
  }
  int st = 0;
  ::waitpid(pid, &st, 0);
  return WIFEXITED(st) && WEXITSTATUS(st) == 0;
}

std::string message_of_second_lock(const fs::path& dir) {
  try {
    RunLock second(dir, "second");
  } catch (const RunLockError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(RunLock, ASecondLockInTheSameProcessIsRefusedAndTheFileGoesAtRelease) {
  const fs::path d = fresh("same");
  {
    RunLock first(d, "optimise");
    EXPECT_TRUE(fs::exists(d / ".lock"));
    EXPECT_TRUE(first.stale_owner().empty());
    EXPECT_NE(message_of_second_lock(d).find("in use by this process"), std::string::npos);
    // the refusal must not have dropped the first lock (closing any descriptor of the file would)
    EXPECT_FALSE(another_process_can_lock(d));
  }
  EXPECT_FALSE(fs::exists(d / ".lock"));
  RunLock again(d, "optimise");
  EXPECT_TRUE(again.stale_owner().empty());
}

TEST(RunLock, AFolderAnotherProcessHoldsIsRefusedWithItsPidAndHost) {
  const fs::path d = fresh("other-process");
  Holder holder(d);
  const std::string why = message_of_second_lock(d);
  EXPECT_NE(why.find(d.string() + ": in use by another modloco run"), std::string::npos) << why;
  EXPECT_NE(why.find("pid " + std::to_string(holder.pid()) + " on host "), std::string::npos) << why;
  EXPECT_NE(why.find("(test holder, since "), std::string::npos) << why;
  holder.end();
  EXPECT_FALSE(fs::exists(d / ".lock"));
  RunLock mine(d, "after");
  EXPECT_TRUE(mine.stale_owner().empty());
}

TEST(RunLock, TheLockOfADeadProcessIsTakenOver) {
  const fs::path d = fresh("stale");
  pid_t dead = -1;
  {
    Holder holder(d, /*release_at_end=*/false);
    dead = holder.pid();
  }
  ASSERT_TRUE(fs::exists(d / ".lock"));  // left behind, as by kill -9
  RunLock mine(d, "optimise");
  EXPECT_NE(mine.stale_owner().find("pid " + std::to_string(dead) + " on host "), std::string::npos)
      << mine.stale_owner();
  std::ifstream in(d / ".lock");
  std::string first_line;
  std::getline(in, first_line);
  EXPECT_EQ(first_line, "pid=" + std::to_string(::getpid()));
}

TEST(RunLock, AStaleLockFileOfAnotherFormatIsTakenOverToo) {
  const fs::path d = fresh("empty-file");
  std::ofstream(d / ".lock").close();  // what sweeps before this lock left in their folders
  RunLock mine(d, "sweep");
  EXPECT_TRUE(mine.stale_owner().empty());
}

// the case: a second identical optimisation into a folder in use used to run as well (and double the log)
TEST(RunLockCli, OptimiseAndSweepRefuseAFolderInUse) {
  const fs::path d = fresh("cli");
  Holder holder(d);
  const std::string src = MODLOCO_SOURCE_DIR;
  const auto opt = modloco::test::run_cli_split("optimise --group " + src + "/data/groups/chain4.json --algo random"
                                                " --budget 20s --seed 1 --out " + d.string(),
                                                fresh("cli-scratch"));
  EXPECT_EQ(opt.code, 2) << opt.err;
  EXPECT_NE(opt.err.find("in use by another modloco run, pid " + std::to_string(holder.pid())), std::string::npos)
      << opt.err;
  const auto sweep = modloco::test::run_cli_split("sweep --config " + src + "/data/sweeps/tiny.toml --out " +
                                                      d.string(), fresh("cli-scratch"));
  EXPECT_EQ(sweep.code, 2) << sweep.err;
  EXPECT_NE(sweep.err.find("in use by another modloco run"), std::string::npos) << sweep.err;
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(d)) left.push_back(e.path().filename().string());
  EXPECT_EQ(left, std::vector<std::string>{".lock"}) << "nothing written beside the holder's lock";
}
