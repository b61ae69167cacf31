// Evaluation on MPI ranks, on the task farm of modloco/parallel.hpp: a candidate is a task (its index, then the problem's
// context and the genes), an evaluation is the task's output (fitness and cost as raw doubles, then the info
// text). The farm hands each task to the next free slot, here or on another rank, and runs it in a forked
// child, so a crash is reported rather than fatal.
#include <signal.h>

#include <cstdint>
#include <cstring>
#include <stdexcept>

#include "modloco/optim/problem.hpp"
#include "modloco/parallel.hpp"
#include "optim/evaluation.hpp"

namespace modloco::optim {

namespace {

// task input: u64 context length, context, doubles (the genes, then the batch's best when the problem has
// fitness_given_best). output: f64 fitness, f64 sim_seconds, info
std::string task_prefix(const std::string& context) {
  const std::uint64_t n = context.size();
  std::string m(sizeof n, '\0');
  std::memcpy(m.data(), &n, sizeof n);
  return m + context;
}

struct Task {
  std::string context;
  Genes genes;
};

Task decode_task(const std::string& in) {
  std::uint64_t n = 0;
  if (in.size() < sizeof n) throw std::runtime_error("optim: damaged task (too short)");
  std::memcpy(&n, in.data(), sizeof n);
  if (n > in.size() - sizeof n || (in.size() - sizeof n - n) % sizeof(double) != 0)
    throw std::runtime_error("optim: damaged task (lengths do not add up)");
  Task t;
  t.context = in.substr(sizeof n, n);
  t.genes.resize((in.size() - sizeof n - n) / sizeof(double));
  if (!t.genes.empty()) std::memcpy(t.genes.data(), in.data() + sizeof n + n, t.genes.size() * sizeof(double));
  return t;
}

std::string encode_evaluation(const Evaluation& e) {
  std::string m(2 * sizeof(double), '\0');
  std::memcpy(m.data(), &e.fitness, sizeof(double));
  std::memcpy(m.data() + sizeof(double), &e.sim_seconds, sizeof(double));
  return m + e.info;
}

bool decode_evaluation(const std::string& out, Evaluation& e) {
  if (out.size() < 2 * sizeof(double)) return false;
  std::memcpy(&e.fitness, out.data(), sizeof(double));
  std::memcpy(&e.sim_seconds, out.data() + sizeof(double), sizeof(double));
  e.info = out.substr(2 * sizeof(double));
  return true;
}

// the genes are followed by the batch's best fitness when the problem has fitness_given_best
std::string evaluate_task(const Problem& p, Genes x) {
  double best = kNoBest;
  if (p.fitness_given_best && !x.empty()) {
    best = x.back();
    x.pop_back();
  }
  if (x.size() != p.dimension())
    throw std::runtime_error("optim: a candidate of " + std::to_string(x.size()) + " genes for a problem of " +
                             std::to_string(p.dimension()));
  return encode_evaluation(evaluate_candidate(p, x, best));
}

volatile sig_atomic_t g_signal = 0;
extern "C" void on_batch_signal(int sig) {
  g_signal = sig;
}

// SIGINT/SIGTERM noted for the length of one batch; the previous handlers come back afterwards
class BatchSignals {
 public:
  BatchSignals() {
    g_signal = 0;
    struct sigaction sa {};
    sa.sa_handler = on_batch_signal;
    ::sigemptyset(&sa.sa_mask);
    ::sigaction(SIGINT, &sa, &old_int_);
    ::sigaction(SIGTERM, &sa, &old_term_);
  }
  ~BatchSignals() {
    ::sigaction(SIGINT, &old_int_, nullptr);
    ::sigaction(SIGTERM, &old_term_, nullptr);
  }
  BatchSignals(const BatchSignals&) = delete;
  BatchSignals& operator=(const BatchSignals&) = delete;

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

}  // namespace

struct MpiEvaluator::Impl {
  Problem problem;
  std::string prefix;
  std::unique_ptr<FarmBackend> local, remote;
  std::uint64_t batches = 0;
};

MpiEvaluator::MpiEvaluator(Problem problem, std::string context, MpiSession& session, unsigned jobs)
    : impl_(std::make_unique<Impl>()) {
  validate(problem);
  if (jobs == 0) throw std::invalid_argument("optim: jobs must be at least 1, got 0");
  if (session.rank() != 0 || session.size() < 2)
    throw std::logic_error("optim: an MpiEvaluator lives on rank 0 of several ranks");
  impl_->problem = std::move(problem);
  impl_->prefix = task_prefix(context);
  const Problem* p = &impl_->problem;
  // rank 0's own slots evaluate its problem directly: it is the one `context` describes
  impl_->local = make_process_backend(
      [p](const std::string& in) { return evaluate_task(*p, decode_task(in).genes); }, jobs);
  impl_->remote = session.workers(jobs);
}

MpiEvaluator::~MpiEvaluator() = default;

unsigned MpiEvaluator::concurrency() const {
  return static_cast<unsigned>(impl_->local->capacity() + impl_->remote->capacity());
}

std::vector<Evaluation> MpiEvaluator::evaluate(const std::vector<Genes>& candidates, double best) {
  Impl& m = *impl_;
  const std::size_t n = candidates.size();
  ++m.batches;
  std::vector<FarmTask> tasks;
  tasks.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (candidates[i].size() != m.problem.dimension())
      throw std::invalid_argument("optim: " + detail::candidate_name(i, n) + " has " +
                                  std::to_string(candidates[i].size()) + " genes, the problem has " +
                                  std::to_string(m.problem.dimension()));
    std::string in = m.prefix;
    in.append(reinterpret_cast<const char*>(candidates[i].data()), candidates[i].size() * sizeof(double));
    if (m.problem.fitness_given_best) in.append(reinterpret_cast<const char*>(&best), sizeof best);
    tasks.push_back({i, std::move(in)});
  }
  std::vector<Evaluation> out(n);
  std::vector<std::string> where(n);
  std::string damaged;
  FarmOutcome f;
  {
    BatchSignals guard;
    f = run_farm(
        tasks, {m.local.get(), m.remote.get()},
        [&](const FarmResult& r) {
          if (!decode_evaluation(r.output, out[r.id]) && damaged.empty())
            damaged = "optim: the evaluation of " + detail::candidate_name(r.id, n) + " came back damaged from " +
                      r.where;
          where[r.id] = r.where;
        },
        [] { return g_signal != 0; });
  }
  const std::string batch = " of batch " + std::to_string(m.batches);
  if (f.interrupted) {
    std::string w = "optim: interrupted by signal " + std::to_string(static_cast<int>(g_signal)) +
                    " while evaluating; abandoned in flight:";
    if (f.lost.empty()) w += " none";
    for (const auto& l : f.lost) w += " " + detail::candidate_name(l.id, n) + " (" + l.where + ")";
    throw EvaluationLost(w + batch, true);
  }
  if (!f.lost.empty()) {
    const FarmResult& l = f.lost.front();
    if (l.output.rfind("failed: ", 0) == 0)
      throw std::runtime_error("optim: evaluating " + detail::candidate_name(l.id, n) + batch + " failed on " +
                               l.where + ": " + l.output.substr(8));
    throw EvaluationLost("optim: " + detail::candidate_name(l.id, n) + batch + " was lost on " + l.where + ": " +
                             l.output,
                         false);
  }
  if (!damaged.empty()) throw std::runtime_error(damaged);
  for (std::size_t i = 0; i < n; ++i) detail::finish_evaluation(m.problem, i, n, out[i]);
  return out;
}

int serve_evaluations(MpiSession& session, const std::function<Problem(const std::string& context)>& make_problem,
                      unsigned jobs) {
  return session.serve(
      [make_problem](const std::string& in) {
        const Task t = decode_task(in);
        const Problem p = make_problem(t.context);
        return evaluate_task(p, t.genes);
      },
      jobs);
}

}  // namespace modloco::optim
