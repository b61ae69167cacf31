#pragma once
/// The lock of a run folder: one modloco process at a time writes into an optimisation, sweep or demo folder.
#include <filesystem>
#include <string>
#include <string_view>

#include "modloco/files.hpp"

namespace modloco {

/// a folder another process (or this one) holds: bad input, exit code 2; what() names the folder and the owner
class RunLockError : public OutputDirError {
 public:
  using OutputDirError::OutputDirError;
};

/// Holds `dir/.lock` while alive: a POSIX record lock on the file, which the kernel releases when the process
/// dies however it dies, and in the file the owner's pid, host and command for the message a second process
/// gets. A lock file whose lock nobody holds was left by a process that died: it is taken over (stale_owner()
/// says whose it was). Forked children do not inherit the lock. Released (the file removed) by the destructor.
class RunLock {
 public:
  /// lock the existing folder `dir` for `command` ("optimise", "sweep", "demo"); throws RunLockError when it is
  /// in use, std::runtime_error naming the file when the lock file cannot be made
  RunLock(const std::filesystem::path& dir, std::string_view command);
  ~RunLock();
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;

  /// the contents of the stale lock file taken over, one line ("pid 123 on host h (optimise)"); "" if none
  const std::string& stale_owner() const { return stale_owner_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::string stale_owner_;
  int fd_ = -1;
  long pid_ = 0;  // the process that took it: a forked child leaving by a normal exit does not release it
  unsigned long long dev_ = 0, ino_ = 0;
};

}  // namespace modloco
