// The lock of a run folder. A POSIX record lock does the locking: the kernel drops it when its process dies,
// so a lock left by a killed run is never mistaken for a live one, and a pid that the system has since reused
// cannot keep a folder locked. The file's text only tells a second process whom it is waiting for.
#include "modloco/run_lock.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <mutex>
#include <set>
#include <utility>

namespace modloco {

namespace {

// Record locks belong to a process, not to a descriptor: a second lock of the same file in this process would
// succeed, and closing its descriptor would drop the first one. So this process's own locks are kept here and
// a second lock of one of them is refused before the file is opened again.
std::mutex g_mutex;
std::set<std::pair<unsigned long long, unsigned long long>> g_held;

std::string read_all(int fd) {
  std::string text(4096, '\0');
  const ssize_t n = ::pread(fd, text.data(), text.size(), 0);
  text.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
  return text;
}

// "pid 123 on host h (optimise, since 2026-12-17T05:40:00Z)" from the file's lines; "" for an empty file
std::string describe(const std::string& text) {
  std::string pid, host, command, since;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t nl = std::min(text.find('\n', pos), text.size());
    const std::string line = text.substr(pos, nl - pos);
    pos = nl + 1;
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = line.substr(0, eq), value = line.substr(eq + 1);
    if (key == "pid") pid = value;
    else if (key == "host") host = value;
    else if (key == "command") command = value;
    else if (key == "since") since = value;
  }
  if (pid.empty() && host.empty()) return "";
  return "pid " + (pid.empty() ? "?" : pid) + " on host " + (host.empty() ? "?" : host) + " (" +
         (command.empty() ? "?" : command) + (since.empty() ? "" : ", since " + since) + ")";
}

std::string host_name() {
  char buf[256] = {};
  if (::gethostname(buf, sizeof buf - 1) != 0) return "?";
  return buf;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  ::gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace

RunLock::RunLock(const std::filesystem::path& dir, std::string_view command) : path_(dir / ".lock") {
  const std::lock_guard<std::mutex> guard(g_mutex);
  // The owner removes the file when it releases the lock; a process that opened the file just before that
  // holds a lock on a file no one else sees, so it checks that the path still names its file and tries again.
  for (int attempt = 0;; ++attempt) {
    struct stat st {};
    if (::stat(path_.c_str(), &st) == 0 && g_held.count({st.st_dev, st.st_ino}))
      throw RunLockError(dir.string() + ": in use by this process (a second run into the same folder)");
    fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd_ < 0) throw std::runtime_error(path_.string() + ": cannot create the lock file: " + std::strerror(errno));
    struct flock fl {};
    fl.l_type = F_WRLCK;
    fl.l_whence = SEEK_SET;
    if (::fcntl(fd_, F_SETLK, &fl) != 0) {
      const int err = errno;
      std::string who = describe(read_all(fd_));
      if (who.empty()) {  // a lock file another version of modloco left empty: ask the kernel
        struct flock q {};
        q.l_type = F_WRLCK;
        q.l_whence = SEEK_SET;
        if (::fcntl(fd_, F_GETLK, &q) == 0 && q.l_type != F_UNLCK) who = "pid " + std::to_string(q.l_pid);
      }
      ::close(fd_);
      fd_ = -1;
      if (err == EACCES || err == EAGAIN)
        throw RunLockError(dir.string() + ": in use by another modloco run" + (who.empty() ? "" : ", " + who) +
                           "; wait for it to end or choose another --out folder");
      // ENOLCK: a file system without record locks (some network mounts); without them no lock can be trusted
      throw std::runtime_error(path_.string() + ": cannot lock the run folder: " + std::strerror(err));
    }
    struct stat mine {}, now {};
    if (::fstat(fd_, &mine) == 0 && ::stat(path_.c_str(), &now) == 0 && mine.st_dev == now.st_dev &&
        mine.st_ino == now.st_ino) {
      dev_ = mine.st_dev;
      ino_ = mine.st_ino;
      break;
    }
    ::close(fd_);
    fd_ = -1;
    if (attempt == 100) throw std::runtime_error(path_.string() + ": the lock file keeps being replaced");
  }
  // a text left behind is a lock whose owner died without releasing it (killed, or its machine went down)
  stale_owner_ = describe(read_all(fd_));
  const std::string text = "pid=" + std::to_string(::getpid()) + "\nhost=" + host_name() + "\ncommand=" +
                           std::string(command) + "\nsince=" + utc_now() + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, text.data(), text.size(), 0) != static_cast<ssize_t>(text.size())) {
    const std::string why = std::strerror(errno);
    ::unlink(path_.c_str());
    ::close(fd_);
    throw std::runtime_error(path_.string() + ": cannot write the lock file: " + why);
  }
  pid_ = ::getpid();
  g_held.insert({dev_, ino_});
}

RunLock::~RunLock() {
  const std::lock_guard<std::mutex> guard(g_mutex);
  // removed while still locked, so that no one takes over a file that is about to disappear
  if (::getpid() == pid_) ::unlink(path_.c_str());
  ::close(fd_);
  g_held.erase({dev_, ino_});
}

}  // namespace modloco
