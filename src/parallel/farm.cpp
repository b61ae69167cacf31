// Local worker processes, one fork per task: ODE is not thread-safe in Debian's build, a crash in one task
// cannot take the others down, and every task starts from the same parent state whatever ran before.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "modloco/parallel.hpp"
#include "parallel/work_call.hpp"

namespace modloco {

namespace {

std::string hostname() {
  char host[256] = "?";
  ::gethostname(host, sizeof host - 1);
  host[sizeof host - 1] = '\0';
  return host;
}

std::string describe_status(int st) {
  if (WIFSIGNALED(st)) {
    const char* name = ::strsignal(WTERMSIG(st));
    return "killed by signal " + std::to_string(WTERMSIG(st)) + (name ? std::string(" (") + name + ")" : "");
  }
  if (WIFEXITED(st)) return "exited with status " + std::to_string(WEXITSTATUS(st));
  return "ended with wait status " + std::to_string(st);
}

// in the child: the whole reply is status (1 byte), length (8 bytes), text
[[noreturn]] void child_main(int fd, const FarmWork& work, const std::string& input) {
  std::string out;
  const std::uint8_t status = detail::call_work(work, input, out) ? 0 : 1;
  const std::uint64_t len = out.size();
  std::string msg(1 + sizeof len, '\0');
  msg[0] = static_cast<char>(status);
  std::memcpy(msg.data() + 1, &len, sizeof len);
  msg += out;
  std::size_t done = 0;
  while (done < msg.size()) {
    const ssize_t n = ::write(fd, msg.data() + done, msg.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) ::_exit(3);
    done += static_cast<std::size_t>(n);
  }
  ::_exit(0);
}

class ProcessBackend final : public FarmBackend {
 public:
  ProcessBackend(FarmWork work, unsigned jobs) : work_(std::move(work)), jobs_(jobs), host_(hostname()) {
    if (jobs == 0) throw std::invalid_argument("farm: jobs must be at least 1");
  }
  ~ProcessBackend() override { cancel(); }

  std::size_t free() const override { return jobs_ - children_.size(); }
  std::size_t capacity() const override { return jobs_; }
  std::size_t running() const override { return children_.size(); }
  std::vector<std::uint64_t> in_flight() const override {
    std::vector<std::uint64_t> v;
    for (const auto& c : children_) v.push_back(c.id);
    return v;
  }

  void start(const FarmTask& t) override {
    if (free() == 0) throw std::logic_error("farm: start() with no free slot");
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0)
      throw std::runtime_error(std::string("farm: cannot create a pipe: ") + std::strerror(errno));
    const pid_t parent = ::getpid();
    const pid_t pid = ::fork();
    if (pid < 0) {
      const std::string why = std::strerror(errno);
      ::close(fds[0]);
      ::close(fds[1]);
      throw std::runtime_error("farm: cannot fork: " + why);
    }
    if (pid == 0) {
      // a child never returns into the caller: no atexit handlers, no MPI, no flushing of the parent's
      // buffers
      ::signal(SIGINT, SIG_DFL);
      ::signal(SIGTERM, SIG_DFL);
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (::getppid() != parent) ::_exit(4);
      ::close(fds[0]);
      child_main(fds[1], work_, t.input);
    }
    ::close(fds[1]);
    children_.push_back({pid, fds[0], t.id, {}});
  }

  std::vector<FarmResult> poll(int timeout_ms) override {
    std::vector<FarmResult> out;
    if (children_.empty()) return out;
    std::vector<pollfd> pfds;
    for (const auto& c : children_) pfds.push_back({c.fd, POLLIN, 0});
    const int n = ::poll(pfds.data(), pfds.size(), timeout_ms);
    if (n <= 0) return out;  // timeout, or EINTR: the caller looks at its stop flag
    std::vector<std::size_t> finished;
    for (std::size_t i = 0; i < pfds.size(); ++i) {
      if (!(pfds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      char buf[65536];
      const ssize_t r = ::read(children_[i].fd, buf, sizeof buf);
      if (r > 0)
        children_[i].buf.append(buf, static_cast<std::size_t>(r));
      else if (r == 0 || errno != EINTR)
        finished.push_back(i);
    }
    for (auto it = finished.rbegin(); it != finished.rend(); ++it) {
      out.push_back(finish(children_[*it]));
      children_.erase(children_.begin() + static_cast<std::ptrdiff_t>(*it));
    }
    return out;
  }

  std::vector<FarmResult> cancel() override {
    std::vector<FarmResult> out;
    for (auto& c : children_) {
      ::kill(c.pid, SIGKILL);
      ::close(c.fd);
      int st = 0;
      while (::waitpid(c.pid, &st, 0) < 0 && errno == EINTR) {
      }
      out.push_back({c.id, false, "cancelled", where(c.pid)});
    }
    children_.clear();
    return out;
  }

 private:
  struct Child {
    pid_t pid;
    int fd;
    std::uint64_t id;
    std::string buf;
  };

  std::string where(pid_t pid) const { return host_ + " pid " + std::to_string(pid); }

  FarmResult finish(Child& c) {
    ::close(c.fd);
    int st = 0;
    while (::waitpid(c.pid, &st, 0) < 0) {
      if (errno != EINTR) break;
    }
    FarmResult r{c.id, false, {}, where(c.pid)};
    std::uint64_t len = 0;
    const bool framed =
        c.buf.size() >= 9 && (std::memcpy(&len, c.buf.data() + 1, sizeof len), c.buf.size() == 9 + len);
    if (WIFEXITED(st) && WEXITSTATUS(st) == 0 && framed) {
      r.ok = c.buf[0] == 0;
      r.output = c.buf.substr(9);
      if (!r.ok) r.output = "failed: " + r.output;
    } else {
      r.output = "worker process " + describe_status(st) + (framed ? "" : " before it replied");
    }
    return r;
  }

  FarmWork work_;
  unsigned jobs_;
  std::string host_;
  std::vector<Child> children_;
};

}  // namespace

std::unique_ptr<FarmBackend> make_process_backend(const FarmWork& work, unsigned jobs) {
  return std::make_unique<ProcessBackend>(work, jobs);
}

FarmOutcome run_farm(const std::vector<FarmTask>& tasks, const std::vector<FarmBackend*>& backends,
                     const std::function<void(const FarmResult&)>& on_result,
                     const std::function<bool()>& stop) {
  FarmOutcome o;
  std::size_t next = 0;
  for (;;) {
    if (stop && stop()) {
      o.interrupted = true;
      for (FarmBackend* b : backends)
        for (auto& r : b->cancel()) o.lost.push_back(std::move(r));
      return o;
    }
    while (o.lost.empty() && next < tasks.size()) {
      FarmBackend* slot = nullptr;
      for (FarmBackend* b : backends)
        if (b->free() > 0 && (!slot || b->free() > slot->free())) slot = b;
      if (!slot) break;
      slot->start(tasks[next++]);
    }
    std::size_t active = 0;
    for (FarmBackend* b : backends) active += b->running() > 0 ? 1 : 0;
    if (active == 0) break;
    // one busy backend may block a while; several take turns quickly
    const int timeout = active == 1 ? 250 : 10;
    for (FarmBackend* b : backends) {
      if (b->running() == 0) continue;
      for (auto& r : b->poll(timeout)) {
        if (r.ok) {
          on_result(r);
        } else {
          o.lost.push_back(std::move(r));
        }
      }
    }
  }
  o.not_started = tasks.size() - next;
  return o;
}

}  // namespace modloco
