#pragma once
/// The seam between an optimiser and what it optimises: a problem (box-bounded genes, a pure fitness to
/// maximise, a simulated cost per evaluation) and batch evaluators that score many candidates at once, in
/// this process or in worker processes. Nothing here knows about physics or pagmo.
#include <cstddef>
#include <functional>
#include <memory>
#include <string>
#include <vector>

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
  std::vector<double> lower,
      upper;  ///< box bounds per gene, lower <= upper, finite; the dimension is their size
  /// optional partition of the genes into blocks (one per module): each gene index in exactly one block.
  /// Empty means one block holding every gene. Random search draws each block from its own random stream.
  std::vector<std::vector<std::size_t>> blocks;
  double sim_seconds = 0;  ///< simulated seconds one evaluation costs, for budgets (s); > 0
  /// the fitness; called only with genes inside [lower, upper]
  std::function<Evaluation(const Genes&)> fitness;

  std::size_t dimension() const { return lower.size(); }
};

/// throw std::invalid_argument naming the first thing wrong with `p` (bounds, blocks, cost, missing fitness)
void validate(const Problem& p);

/// scores a batch of candidates of one problem. Implementations: in this process (SerialEvaluator), in forked
/// worker processes (ProcessEvaluator); an MPI evaluator (rank 0 sends genes, other ranks run the same
/// problem) implements the same two members.
class BatchEvaluator {
 public:
  virtual ~BatchEvaluator() = default;
  /// evaluate every candidate; results in the order of `candidates`. Every result has a finite fitness and
  /// its sim_seconds filled in. Throws std::runtime_error naming the candidate when one cannot be evaluated
  /// (the fitness threw, returned a non-finite value, or the worker running it died).
  virtual std::vector<Evaluation> evaluate(const std::vector<Genes>& candidates) = 0;
  /// how many candidates are evaluated at the same time (1 for serial)
  virtual unsigned concurrency() const = 0;
};

/// evaluates in the calling process, one candidate after the other
class SerialEvaluator final : public BatchEvaluator {
 public:
  /// `problem` is copied; validate(problem) is checked
  explicit SerialEvaluator(Problem problem);
  std::vector<Evaluation> evaluate(const std::vector<Genes>& candidates) override;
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
  std::vector<Evaluation> evaluate(const std::vector<Genes>& candidates) override;
  unsigned concurrency() const override;
  /// process ids of the workers (for tests and diagnostics)
  std::vector<int> worker_pids() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// jobs == 1: a SerialEvaluator; jobs > 1: a ProcessEvaluator with that many workers; jobs == 0 refused
std::unique_ptr<BatchEvaluator> make_local_evaluator(Problem problem, unsigned jobs);

}  // namespace modloco::optim
