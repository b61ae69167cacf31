#pragma once
// Running the modloco command line from a test: its exit code and output, and scratch folders for its files.
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

extern char** environ;

namespace modloco::test {

struct CliResult {
  int code = -1;
  std::string output;  // stdout and stderr together
};

inline CliResult run_cli(const std::string& args) {
  CliResult r;
  FILE* p = popen((std::string(MODLOCO_CLI) + " " + args + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  std::size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

struct CliSplitResult {
  int code = -1;  // the exit code, or 128 + the signal that ended the process
  std::string out, err;
};

inline std::string slurp(const std::filesystem::path& p);

/// the same with stdout and stderr kept apart (through two files in `scratch_dir`)
inline CliSplitResult run_cli_split(const std::string& args, const std::filesystem::path& scratch_dir) {
  std::filesystem::create_directories(scratch_dir);
  const auto out = scratch_dir / "stdout", err = scratch_dir / "stderr";
  const int status = std::system((std::string(MODLOCO_CLI) + " " + args + " >" + out.string() + " 2>" +
                                  err.string() + " </dev/null").c_str());
  CliSplitResult r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  r.out = slurp(out);
  r.err = slurp(err);
  std::filesystem::remove(out);
  std::filesystem::remove(err);
  return r;
}

/// start `argv` (argv[0] a path) in the background, stdout and stderr into `log`; -1 if it cannot start
inline pid_t spawn_logged(const std::vector<std::string>& argv, const std::filesystem::path& log) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&fa, 1, 2);
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, args[0], &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

/// wait for a spawned process: its exit code, or 128 + the signal that ended it
inline int wait_exit_code(pid_t pid) {
  int st = 0;
  if (waitpid(pid, &st, 0) != pid) return -1;
  return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
}

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// a process as /proc/PID/stat shows it
struct Proc {
  pid_t pid, ppid;
  std::string comm;
};

inline std::vector<Proc> processes() {
  std::vector<Proc> v;
  for (const auto& e : std::filesystem::directory_iterator("/proc")) {
    const std::string n = e.path().filename().string();
    if (n.find_first_not_of("0123456789") != std::string::npos) continue;
    const std::string stat = slurp(e.path() / "stat");
    const auto open = stat.find('('), close = stat.rfind(')');
    if (open == std::string::npos || close == std::string::npos) continue;
    Proc p{std::stoi(n), 0, stat.substr(open + 1, close - open - 1)};
    std::istringstream rest(stat.substr(close + 2));
    char state;
    rest >> state >> p.ppid;
    v.push_back(p);
  }
  return v;
}

/// the processes under `root` (children, their children, ...): a test only ever looks at its own
inline std::vector<Proc> descendants(pid_t root) {
  const auto ps = processes();
  std::vector<Proc> out;
  std::vector<pid_t> frontier{root};
  while (!frontier.empty()) {
    const pid_t p = frontier.back();
    frontier.pop_back();
    for (const auto& q : ps)
      if (q.ppid == p) {
        out.push_back(q);
        frontier.push_back(q.pid);
      }
  }
  return out;
}

inline void write_text(const std::filesystem::path& p, const std::string& text) {
  std::filesystem::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << text;
}

/// an empty folder path (not created) under a per-process scratch folder named after `suite`
inline std::filesystem::path scratch(const std::string& suite, const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / (suite + "_" + std::to_string(::getpid())) / name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d.parent_path());
  return d;
}

}  // namespace modloco::test
