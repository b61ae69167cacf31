// Local worker processes: ODE's collision code is not thread-safe in Debian's build, so parallel
// evaluation forks. Each worker owns one end of a Unix socket pair; candidates and results travel as raw
// bytes, so a value computed in a worker is the very double a serial evaluation gives.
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
#include <string>

#include "modloco/optim/problem.hpp"
#include "optim/evaluation.hpp"

namespace modloco::optim {

namespace {

// parent-side sockets of every live worker of every evaluator: a new worker closes them all, otherwise it
// would keep other workers' sockets open and they would never see end-of-file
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

// request: u64 index, u64 n, n doubles. reply: u64 index, u8 status (0 ok, 1 threw), f64 fitness,
// f64 seconds, u64 length, text (info, or the exception's message)
[[noreturn]] void serve(int fd, const Problem& problem) {
  for (;;) {
    std::uint64_t head[2];
    if (!read_all(fd, head, sizeof head)) ::_exit(0);
    Genes x(head[1]);
    if (!read_all(fd, x.data(), x.size() * sizeof(double))) ::_exit(0);
    std::uint8_t status = 0;
    Evaluation e;
    try {
      e = problem.fitness(x);
    } catch (const std::exception& ex) {
      status = 1;
      e = Evaluation{0, ex.what(), 0};
    } catch (...) {
      status = 1;
      e = Evaluation{0, "unknown exception", 0};
    }
    const std::uint64_t len = e.info.size();
    std::string msg(sizeof head[0] + 1 + 2 * sizeof(double) + sizeof len, '\0');
    char* p = msg.data();
    std::memcpy(p, &head[0], sizeof head[0]);
    p += sizeof head[0];
    std::memcpy(p, &status, 1);
    p += 1;
    std::memcpy(p, &e.fitness, sizeof(double));
    p += sizeof(double);
    std::memcpy(p, &e.sim_seconds, sizeof(double));
    p += sizeof(double);
    std::memcpy(p, &len, sizeof len);
    msg += e.info;
    if (!write_all(fd, msg.data(), msg.size())) ::_exit(0);
  }
}

std::string describe_status(int st) {
  if (WIFSIGNALED(st)) {
    const int sig = WTERMSIG(st);
    const char* name = ::strsignal(sig);
    return "killed by signal " + std::to_string(sig) +
           (name ? std::string(" (") + name + ")" : std::string());
  }
  if (WIFEXITED(st)) return "exited with status " + std::to_string(WEXITSTATUS(st));
  return "stopped (status " + std::to_string(st) + ")";
}

}  // namespace

struct ProcessEvaluator::Impl {
  struct Worker {
    int pid = -1;
    int fd = -1;
    std::optional<std::size_t> running;  // index of the candidate in flight
    std::optional<int> status;           // wait status once reaped
  };
  Problem problem;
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

  std::string death(std::size_t wi, std::size_t index, std::size_t count) {
    Worker& w = workers[wi];
    close_worker(w, false);
    broken = true;
    return "optim: worker process " + std::to_string(wi) + " (pid " + std::to_string(w.pid) + ") " +
           (w.status ? describe_status(*w.status) : std::string("vanished")) + " while evaluating " +
           detail::candidate_name(index, count);
  }
};

ProcessEvaluator::ProcessEvaluator(Problem problem, unsigned jobs) : impl_(std::make_unique<Impl>()) {
  validate(problem);
  if (jobs == 0) throw std::invalid_argument("optim: jobs must be at least 1, got 0");
  impl_->problem = std::move(problem);
  const pid_t parent = ::getpid();
  for (unsigned j = 0; j < jobs; ++j) {
    int sv[2];
    if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) {
      const std::string why = std::strerror(errno);
      for (auto& w : impl_->workers) impl_->close_worker(w, true);
      throw std::runtime_error("optim: cannot create a socket for worker " + std::to_string(j) + ": " + why);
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
      throw std::runtime_error("optim: cannot fork worker " + std::to_string(j) + ": " + why);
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
      serve(sv[1], impl_->problem);
    }
    ::close(sv[1]);
    parent_sockets().push_back(sv[0]);
    impl_->workers.push_back({pid, sv[0], std::nullopt, std::nullopt});
  }
}

ProcessEvaluator::~ProcessEvaluator() {
  // idle workers exit on end-of-file; a worker still running a candidate (after an error) is killed
  for (auto& w : impl_->workers) impl_->close_worker(w, w.running.has_value());
}

unsigned ProcessEvaluator::concurrency() const {
  return static_cast<unsigned>(impl_->workers.size());
}

std::vector<int> ProcessEvaluator::worker_pids() const {
  std::vector<int> v;
  for (const auto& w : impl_->workers) v.push_back(w.pid);
  return v;
}

std::vector<Evaluation> ProcessEvaluator::evaluate(const std::vector<Genes>& candidates) {
  Impl& m = *impl_;
  if (m.broken)
    throw std::runtime_error("optim: this process evaluator lost a worker and cannot be used again");
  const std::size_t n = candidates.size();
  for (std::size_t i = 0; i < n; ++i)
    if (candidates[i].size() != m.problem.dimension())
      throw std::invalid_argument("optim: " + detail::candidate_name(i, n) + " has " +
                                  std::to_string(candidates[i].size()) + " genes, the problem has " +
                                  std::to_string(m.problem.dimension()));
  std::vector<Evaluation> out(n);
  std::string error;  // the first failure; once set nothing new is sent, in-flight work is drained
  std::size_t next = 0;

  auto dispatch = [&](std::size_t wi) {
    Impl::Worker& w = m.workers[wi];
    while (error.empty() && next < n) {
      const std::size_t i = next++;
      std::uint64_t head[2] = {i, candidates[i].size()};
      std::string msg(reinterpret_cast<const char*>(head), sizeof head);
      msg.append(reinterpret_cast<const char*>(candidates[i].data()), candidates[i].size() * sizeof(double));
      w.running = i;
      if (write_all(w.fd, msg.data(), msg.size())) return;
      w.running.reset();
      error = m.death(wi, i, n);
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
      throw std::runtime_error(std::string("optim: poll on the worker sockets failed: ") +
                               std::strerror(errno));
    }
    for (std::size_t k = 0; k < fds.size(); ++k) {
      if (fds[k].revents == 0) continue;
      const std::size_t wi = who[k];
      Impl::Worker& w = m.workers[wi];
      const std::size_t i = *w.running;
      std::uint64_t index = 0, len = 0;
      std::uint8_t status = 0;
      Evaluation e;
      bool ok = read_all(w.fd, &index, sizeof index) && read_all(w.fd, &status, 1) &&
                read_all(w.fd, &e.fitness, sizeof(double)) &&
                read_all(w.fd, &e.sim_seconds, sizeof(double)) && read_all(w.fd, &len, sizeof len);
      if (ok) {
        e.info.resize(len);
        ok = len == 0 || read_all(w.fd, e.info.data(), len);
      }
      w.running.reset();
      if (!ok) {
        const std::string d = m.death(wi, i, n);
        if (error.empty()) error = d;
        continue;
      }
      if (index != i) {
        if (error.empty())
          error = "optim: worker " + std::to_string(wi) + " answered for candidate " + std::to_string(index) +
                  " while running " + detail::candidate_name(i, n);
        m.broken = true;
        continue;
      }
      if (status != 0) {
        if (error.empty()) error = "optim: evaluating " + detail::candidate_name(i, n) + " failed: " + e.info;
        continue;
      }
      try {
        detail::finish_evaluation(m.problem, i, n, e);
      } catch (const std::exception& ex) {
        if (error.empty()) error = ex.what();
        continue;
      }
      out[i] = std::move(e);
      dispatch(wi);
    }
  }
  if (!error.empty()) throw std::runtime_error(error);
  return out;
}

}  // namespace modloco::optim
