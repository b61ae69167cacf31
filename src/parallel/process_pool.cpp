// Long-lived local worker processes: ODE's collision code is not thread-safe in Debian's build, so parallel work
// forks. Each worker owns one end of a Unix socket pair; requests and replies travel as raw bytes, so a value
// computed in a worker is the very value the caller would have computed.
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <optional>
#include <stdexcept>

#include "modloco/parallel.hpp"
#include "parallel/work_call.hpp"

namespace modloco {

namespace {

// parent-side sockets of every live worker of every pool: a new worker closes them all, otherwise it would keep
// other workers' sockets open and they would never see end-of-file
std::vector<int>& parent_sockets() {
  static std::vector<int> fds;
  return fds;
}

void forget_socket(int fd) {
  auto& v = parent_sockets();
  v.erase(std::remove(v.begin(), v.end(), fd), v.end());
}

// false on end-of-file or a broken connection before all bytes arrived
bool read_all(int fd, void* data, std::size_t n) {
  auto* p = static_cast<char*>(data);
  while (n > 0) {
    const ssize_t r = ::recv(fd, p, n, 0);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    p += r;
    n -= static_cast<std::size_t>(r);
  }
  return true;
}

bool write_all(int fd, const void* data, std::size_t n) {
  const auto* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t r = ::send(fd, p, n, MSG_NOSIGNAL);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) return false;
    p += r;
    n -= static_cast<std::size_t>(r);
  }
  return true;
}

// request: u64 index, u64 length, bytes. reply: u64 index, u8 status (0 ok, 1 threw), u64 length, bytes (the
// reply, or the exception's message)
[[noreturn]] void serve(int fd, const ProcessPool::Work& work) {
  for (;;) {
    std::uint64_t head[2];
    if (!read_all(fd, head, sizeof head)) ::_exit(0);
    std::string request(head[1], '\0');
    if (!read_all(fd, request.data(), request.size())) ::_exit(0);
    std::string out;
    const std::uint8_t status = detail::call_work(work, request, out) ? 0 : 1;
    const std::uint64_t len = out.size();
    std::string msg(sizeof head[0] + 1 + sizeof len, '\0');
    std::memcpy(msg.data(), &head[0], sizeof head[0]);
    std::memcpy(msg.data() + sizeof head[0], &status, 1);
    std::memcpy(msg.data() + sizeof head[0] + 1, &len, sizeof len);
    msg += out;
    if (!write_all(fd, msg.data(), msg.size())) ::_exit(0);
  }
}

std::string describe_status(int st) {
  if (WIFSIGNALED(st)) {
    const int sig = WTERMSIG(st);
    const char* name = ::strsignal(sig);
    return "killed by signal " + std::to_string(sig) + (name ? std::string(" (") + name + ")" : std::string());
  }
  if (WIFEXITED(st)) return "exited with status " + std::to_string(WEXITSTATUS(st));
  return "stopped (status " + std::to_string(st) + ")";
}

}  // namespace

struct ProcessPool::Impl {
  struct Worker {
    int pid = -1;
    int fd = -1;
    std::optional<std::size_t> running;  // index of the request in flight
    std::optional<int> status;           // wait status once reaped
  };
  Work work;
  std::string who, doing, item;
  std::vector<Worker> workers;
  bool broken = false;

  void reap(Worker& w) {
    if (w.status || w.pid < 0) return;
    int st = 0;
    while (::waitpid(w.pid, &st, 0) < 0) {
      if (errno != EINTR) {
        st = 0;
        break;
      }
    }
    w.status = st;
  }

  void close_worker(Worker& w, bool kill_it) {
    if (w.fd >= 0) {
      forget_socket(w.fd);
      ::close(w.fd);
      w.fd = -1;
    }
    if (kill_it && w.pid > 0 && !w.status) ::kill(w.pid, SIGKILL);
    reap(w);
  }

  std::string death(std::size_t wi, const std::string& what) {
    Worker& w = workers[wi];
    close_worker(w, false);
    broken = true;
    return who + ": worker process " + std::to_string(wi) + " (pid " + std::to_string(w.pid) + ") " +
           (w.status ? describe_status(*w.status) : std::string("vanished")) + " while " + doing + " " + what;
  }
};

ProcessPool::ProcessPool(Work work, unsigned jobs, std::string who, std::string doing, std::string item)
    : impl_(std::make_unique<Impl>()) {
  impl_->work = std::move(work);
  impl_->who = std::move(who);
  impl_->doing = std::move(doing);
  impl_->item = std::move(item);
  const std::string& who_ = impl_->who;
  const pid_t parent = ::getpid();
  for (unsigned j = 0; j < jobs; ++j) {
    int sv[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) {
      const std::string why = std::strerror(errno);
      for (auto& w : impl_->workers) impl_->close_worker(w, true);
      throw std::runtime_error(who_ + ": cannot create a socket for worker " + std::to_string(j) + ": " + why);
    }
    // block the stop signals across fork so a worker cannot die of one before it ignores them
    sigset_t stop, old;
    ::sigemptyset(&stop);
    ::sigaddset(&stop, SIGINT);
    ::sigaddset(&stop, SIGTERM);
    ::sigprocmask(SIG_BLOCK, &stop, &old);
    const pid_t pid = ::fork();
    if (pid != 0) ::sigprocmask(SIG_SETMASK, &old, nullptr);
    if (pid < 0) {
      const std::string why = std::strerror(errno);
      ::close(sv[0]);
      ::close(sv[1]);
      for (auto& w : impl_->workers) impl_->close_worker(w, true);
      throw std::runtime_error(who_ + ": cannot fork worker " + std::to_string(j) + ": " + why);
    }
    if (pid == 0) {
      // the worker: never returns into the caller's stack, never runs its atexit handlers
      ::signal(SIGINT, SIG_IGN);
      ::signal(SIGTERM, SIG_IGN);
      ::sigprocmask(SIG_SETMASK, &old, nullptr);
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (::getppid() != parent) ::_exit(0);
      ::close(sv[0]);
      for (int fd : parent_sockets()) ::close(fd);
      serve(sv[1], impl_->work);
    }
    ::close(sv[1]);
    parent_sockets().push_back(sv[0]);
    impl_->workers.push_back({pid, sv[0], std::nullopt, std::nullopt});
  }
}

ProcessPool::~ProcessPool() {
  for (auto& w : impl_->workers) impl_->close_worker(w, w.running.has_value());
}

unsigned ProcessPool::size() const {
  return static_cast<unsigned>(impl_->workers.size());
}

std::vector<int> ProcessPool::pids() const {
  std::vector<int> v;
  for (const auto& w : impl_->workers) v.push_back(w.pid);
  return v;
}

bool ProcessPool::broken() const {
  return impl_->broken;
}

std::string ProcessPool::run(const std::vector<std::string>& requests,
                             const std::function<std::string(std::size_t, std::string&)>& accept,
                             const std::function<std::string(std::size_t)>& name) {
  Impl& m = *impl_;
  const std::size_t n = requests.size();
  std::string error;  // the first failure; once set nothing new is sent, in-flight work is drained
  std::size_t next = 0;

  auto dispatch = [&](std::size_t wi) {
    Impl::Worker& w = m.workers[wi];
    while (error.empty() && next < n) {
      const std::size_t i = next++;
      const std::uint64_t head[2] = {i, requests[i].size()};
      std::string msg(reinterpret_cast<const char*>(head), sizeof head);
      msg += requests[i];
      w.running = i;
      if (write_all(w.fd, msg.data(), msg.size())) return;
      w.running.reset();
      error = m.death(wi, name(i));
    }
  };

  for (std::size_t wi = 0; wi < m.workers.size(); ++wi) dispatch(wi);
  for (;;) {
    std::vector<pollfd> fds;
    std::vector<std::size_t> who;
    for (std::size_t wi = 0; wi < m.workers.size(); ++wi)
      if (m.workers[wi].running) {
        fds.push_back({m.workers[wi].fd, POLLIN, 0});
        who.push_back(wi);
      }
    if (fds.empty()) break;
    if (::poll(fds.data(), fds.size(), -1) < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error(m.who + ": poll on the worker sockets failed: " + std::strerror(errno));
    }
    for (std::size_t k = 0; k < fds.size(); ++k) {
      if (fds[k].revents == 0) continue;
      const std::size_t wi = who[k];
      Impl::Worker& w = m.workers[wi];
      const std::size_t i = *w.running;
      std::uint64_t index = 0, len = 0;
      std::uint8_t status = 0;
      std::string reply;
      bool ok = read_all(w.fd, &index, sizeof index) && read_all(w.fd, &status, 1) &&
                read_all(w.fd, &len, sizeof len);
      if (ok) {
        reply.resize(len);
        ok = len == 0 || read_all(w.fd, reply.data(), len);
      }
      w.running.reset();
      if (!ok) {
        const std::string d = m.death(wi, name(i));
        if (error.empty()) error = d;
        continue;
      }
      if (index != i) {
        if (error.empty())
          error = m.who + ": worker " + std::to_string(wi) + " answered for " + m.item + " " +
                  std::to_string(index) + " while running " + name(i);
        m.broken = true;
        continue;
      }
      if (status != 0) {
        if (error.empty()) error = m.who + ": " + m.doing + " " + name(i) + " failed: " + reply;
        continue;
      }
      if (std::string why = accept(i, reply); !why.empty()) {
        if (error.empty()) error = std::move(why);
        continue;
      }
      dispatch(wi);
    }
  }
  return error;
}

}  // namespace modloco
