#pragma once
/// The seam between an optimiser and what it optimises: a problem (box-bounded genes, a pure fitness to
/// maximise, a simulated cost per evaluation) and batch evaluators that score many candidates at once, in
/// this process or in worker processes. Nothing here knows about physics or pagmo.
#include <cstddef>
#include <functional>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace modloco {
class MpiSession;  // modloco/parallel.hpp
}

namespace modloco::optim {

/// one candidate: a value per gene, inside the problem's box
using Genes = std::vector<double>;

/// what one evaluation returns
struct Evaluation {
  double fitness = 0;  ///< to MAXIMISE; must be finite (score a failed or rejected run with e.g. 0)
  std::string info;    ///< free text kept with the result, e.g. which honesty check rejected it; "" if none
  double sim_seconds = -1;  ///< simulated seconds this evaluation cost (s); negative: Problem::sim_seconds
};

/// a problem to maximise. `fitness` must be pure and deterministic: the same genes give the same Evaluation,
/// bit for bit, in any process and in any order; that is what makes runs independent of --jobs and resumable.
struct Problem {
  std::string name;  ///< identifies the problem; a resumed run must have the same name
  /// what the fitness measures, with its unit, for the y axis of progress.png, e.g. "distance in 20 s (m)";
  /// empty: "fitness"
  std::string fitness_label;
  std::vector<double> lower,
      upper;  ///< box bounds per gene, lower <= upper, finite; the dimension is their size
  /// optional partition of the genes into blocks (one per module): each gene index in exactly one block.
  /// Empty means one block holding every gene. Random search draws each block from its own random stream.
  std::vector<std::vector<std::size_t>> blocks;
  double sim_seconds = 0;  ///< simulated seconds one evaluation costs, for budgets (s); > 0
  /// the fitness; called only with genes inside [lower, upper]
  std::function<Evaluation(const Genes&)> fitness;
  /// optional: the fitness of a candidate when the best fitness the run found before the candidate's batch is
  /// `best` (-infinity before the first result). For a problem with a costly check that matters only for a
  /// candidate that could become the best: the gait problem with locomotion.step_check_policy = "best" skips
  /// the finer-step re-runs of a gait that does not beat `best`. Must be pure in (genes, best), and a candidate
  /// that beats `best` must get what `fitness` gives it. When set, every evaluator calls this instead of `fitness`
  /// (the batch's `best` travels with each candidate), so results do not depend on how many workers there are.
  std::function<Evaluation(const Genes&, double best)> fitness_given_best;

  std::size_t dimension() const { return lower.size(); }
};

/// throw std::invalid_argument naming the first thing wrong with `p` (bounds, blocks, cost, missing fitness)
void validate(const Problem& p);

/// p.fitness_given_best(x, best) when the problem has one, else p.fitness(x)
Evaluation evaluate_candidate(const Problem& p, const Genes& x, double best);

/// the `best` of a batch before any result: every candidate is checked in full
inline constexpr double kNoBest = -std::numeric_limits<double>::infinity();

/// scores a batch of candidates of one problem. Implementations: in this process (SerialEvaluator), in forked
/// worker processes (ProcessEvaluator), on MPI ranks (MpiEvaluator).
class BatchEvaluator {
 public:
  virtual ~BatchEvaluator() = default;
  /// evaluate every candidate; results in the order of `candidates`. Every result has a finite fitness and
  /// its sim_seconds filled in. Throws std::runtime_error naming the candidate when one cannot be evaluated
  /// (the fitness threw, returned a non-finite value, or the worker running it died). `best`: the run's best
  /// fitness before this batch, for a problem with fitness_given_best (ignored by any other)
  virtual std::vector<Evaluation> evaluate(const std::vector<Genes>& candidates, double best) = 0;
  /// the same before any result (best = kNoBest)
  std::vector<Evaluation> evaluate(const std::vector<Genes>& candidates) { return evaluate(candidates, kNoBest); }
  /// how many candidates are evaluated at the same time (1 for serial)
  virtual unsigned concurrency() const = 0;
};

/// evaluates in the calling process, one candidate after the other
class SerialEvaluator final : public BatchEvaluator {
 public:
  /// `problem` is copied; validate(problem) is checked
  explicit SerialEvaluator(Problem problem);
  using BatchEvaluator::evaluate;
  std::vector<Evaluation> evaluate(const std::vector<Genes>& candidates, double best) override;
  unsigned concurrency() const override { return 1; }

 private:
  Problem problem_;
};

/// evaluates in `jobs` worker processes forked when it is constructed: build the problem (load the group,
/// set up whatever the fitness needs) first, then make the evaluator, so every worker starts from the same
/// memory. Candidates go over a socket as raw doubles and results come back as raw doubles, so values are
/// exactly those of a serial evaluation. Workers ignore SIGINT/SIGTERM (the parent decides when to stop) and
/// die with the parent. A worker that dies is reported as an error naming the candidate it was running; the
/// evaluator is unusable afterwards. Not thread-safe: use it from one thread.
class ProcessEvaluator final : public BatchEvaluator {
 public:
  ProcessEvaluator(Problem problem, unsigned jobs);
  ~ProcessEvaluator() override;
  ProcessEvaluator(const ProcessEvaluator&) = delete;
  ProcessEvaluator& operator=(const ProcessEvaluator&) = delete;
  using BatchEvaluator::evaluate;
  std::vector<Evaluation> evaluate(const std::vector<Genes>& candidates, double best) override;
  unsigned concurrency() const override;
  /// process ids of the workers (for tests and diagnostics)
  std::vector<int> worker_pids() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// jobs == 1: a SerialEvaluator; jobs > 1: a ProcessEvaluator with that many workers; jobs == 0 refused
std::unique_ptr<BatchEvaluator> make_local_evaluator(Problem problem, unsigned jobs);

/// an evaluation that did not come back: the process running it died (or, with `interrupted`, a SIGINT or
/// SIGTERM abandoned the batch). what() names the candidate(s) and where they ran.
class EvaluationLost : public std::runtime_error {
 public:
  EvaluationLost(const std::string& what, bool interrupted)
      : std::runtime_error(what), interrupted_(interrupted) {}
  bool interrupted() const { return interrupted_; }

 private:
  bool interrupted_;
};

/// evaluates on MPI ranks through the task farm (modloco/parallel.hpp: run_farm over a process backend
/// and MpiSession::workers): on rank 0, `jobs` forked evaluations at a time in this process and `jobs` on every
/// other rank, each candidate handed to the next free slot. A candidate travels as `context` followed by its
/// genes as raw doubles; the worker rank builds the problem from `context` (serve_evaluations), so ranks read no
/// file; the fitness and cost come back as raw doubles, so values are exactly those of a serial evaluation.
/// A forked evaluation that dies throws EvaluationLost naming the candidate and its rank, host and pid (the
/// evaluations in flight elsewhere are finished first). SIGINT or SIGTERM during a batch (mpirun sends SIGTERM
/// when a rank dies) abandons the batch: EvaluationLost with interrupted() true, naming what was in flight.
class MpiEvaluator final : public BatchEvaluator {
 public:
  /// `session` must be rank 0 of several; `problem` must be what `context` builds on the workers
  MpiEvaluator(Problem problem, std::string context, MpiSession& session, unsigned jobs);
  ~MpiEvaluator() override;
  MpiEvaluator(const MpiEvaluator&) = delete;
  MpiEvaluator& operator=(const MpiEvaluator&) = delete;
  using BatchEvaluator::evaluate;
  std::vector<Evaluation> evaluate(const std::vector<Genes>& candidates, double best) override;
  unsigned concurrency() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// on an MPI worker rank: evaluate the candidates rank 0's MpiEvaluator sends, `jobs` at a time (each in a
/// forked child, the problem built by `make_problem` from the candidate's context), until rank 0 says stop;
/// returns the exit code
int serve_evaluations(MpiSession& session, const std::function<Problem(const std::string& context)>& make_problem,
                      unsigned jobs);

}  // namespace modloco::optim
