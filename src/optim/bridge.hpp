#pragma once
// How pagmo reaches a modloco problem. pagmo minimises, so the problem it sees returns -fitness. Every
// evaluation of a run goes through one Ledger, which counts evaluations and simulated seconds, keeps the best
// candidate with its info string, and batches work for the evaluator:
//  - pagmo algorithms that take a bfe (our GA, random search, pso_gen) call batch_fitness: one batch;
//  - generational pagmo algorithms that call fitness() one candidate at a time (cmaes, de, ...) are run twice
//    per generation: first on copies with a recording problem that only notes which candidates are asked for,
//    then for real, answering from a cache filled by one batch evaluation of the recorded candidates;
//  - anything else is evaluated one candidate at a time.
// Answers within one step are cached by exact genes (the fitness is pure), so asking twice costs nothing.
// Under the budget stop "exact" the ledger counts candidates one by one in the order they were asked for and
// throws BudgetSpent before counting one once the budget is spent; what the step evaluated is kept in a journal
// that a resumed run answers from when it replays the step (docs/optimisers.md, "Budgets").
#include <limits>
#include <cstdint>
#include <memory>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>
#include <pagmo/s11n.hpp>
#include <pagmo/types.hpp>
#include <string>
#include <utility>
#include <vector>

#include "modloco/optim/problem.hpp"

namespace modloco::optim::detail {

/// the best candidate of a run
struct Best {
  bool valid = false;
  Genes genes;
  Evaluation eval;
  std::uint64_t at_evaluation = 0;  ///< 1-based count of the evaluation that found it
  double at_seconds = 0;            ///< cumulative simulated seconds when it was found (s)
};

/// thrown by the ledger when the budget is spent inside a step (budget stop "exact"); the driver abandons the
/// step. Deliberately not a std::exception, so that no handler for errors takes it for one.
struct BudgetSpent {};

/// a candidate evaluated in the step in flight
struct Done {
  Genes x;
  Evaluation eval;
};

/// what a run has counted: the ledger's totals at a moment, to write or restore
struct Totals {
  std::uint64_t evaluations = 0;
  double sim_seconds = 0;
  Best best;
  std::uint64_t unused_prefetch = 0;
};

class Ledger {
 public:
  enum class Mode { direct, record, replay };

  Ledger(const Problem& p, BatchEvaluator& ev) : problem_(p), evaluator_(ev) {}

  /// start a step: forget the previous step's cache and recordings
  void begin_step(Mode m);
  void set_mode(Mode m) { mode_ = m; }
  Mode mode() const { return mode_; }

  /// fitness values (maximised) of candidates, evaluated as one batch except for cached ones
  std::vector<double> evaluate(const std::vector<Genes>& xs);
  /// pagmo's view: the same with the answers negated (minimised); in record mode notes the candidates and
  /// answers 0
  pagmo::vector_double minimised(const std::vector<Genes>& xs);
  /// in replay mode: evaluate everything recorded so far as one batch and cache the answers
  void evaluate_recorded();

  const Problem& problem() const { return problem_; }
  std::uint64_t evaluations() const { return evaluations_; }
  double sim_seconds() const { return sim_seconds_; }
  const Best& best() const { return best_; }
  /// candidates evaluated on a recording that the real pass never asked for (wasted budget)
  std::uint64_t unused_prefetch() const { return unused_prefetch_; }
  /// cache answers never asked for in this step are counted as unused when the step ends
  void end_step();

  void restore(std::uint64_t evaluations, double sim_seconds, Best best, std::uint64_t unused) {
    evaluations_ = evaluations;
    sim_seconds_ = sim_seconds;
    best_ = std::move(best);
    unused_prefetch_ = unused;
  }
  Totals totals() const { return {evaluations_, sim_seconds_, best_, unused_prefetch_}; }

  /// budget stop "exact": no candidate is counted once sim_seconds() has reached `seconds`; the default
  /// (infinity) counts every candidate a step asks for, and the driver stops between steps
  void set_budget(double seconds) { budget_ = seconds; }
  bool exact() const { return budget_ < std::numeric_limits<double>::infinity(); }
  /// the candidates counted since the last finished step, in the order they were counted: what a checkpoint
  /// keeps of a step cut by the budget (those evaluated ahead of the cut are left out, since how many there are
  /// depends on the number of workers)
  const std::vector<Done>& counted_in_step() const { return counted_; }
  /// answers for the step to be replayed, from the checkpoint of a run whose budget ran out inside it
  void preload_journal(std::vector<Done> done) { journal_ = std::move(done); }
  /// the step in flight is finished: its journal is no longer needed
  void clear_journal() {
    journal_.clear();
    counted_.clear();
  }

 private:
  struct Entry {
    Genes x;
    double fitness;
    bool used;
  };
  Genes clip(const Genes& x) const;
  Entry* find(const Genes& x);
  void count(Genes x, const Evaluation& e);
  void evaluate_counted(std::vector<Genes>& batch, double bar);

  const Problem& problem_;
  BatchEvaluator& evaluator_;
  Mode mode_ = Mode::direct;
  std::vector<Entry> cache_;
  std::vector<Genes> recorded_;
  std::uint64_t evaluations_ = 0;
  double sim_seconds_ = 0;
  Best best_;
  std::uint64_t unused_prefetch_ = 0;
  double budget_ = std::numeric_limits<double>::infinity();
  std::vector<Done> journal_;  // every result of the step in flight (exact only), answers for a replay first
  std::vector<Done> counted_;  // those counted (exact only)
};

/// the pagmo user-defined problem: bounds and name are serialised, the ledger is attached after loading
class PagmoProblem {
 public:
  PagmoProblem() = default;
  PagmoProblem(std::vector<double> lo, std::vector<double> hi, std::string name)
      : lo_(std::move(lo)), hi_(std::move(hi)), name_(std::move(name)) {}

  void attach(std::shared_ptr<Ledger> l) { ledger_ = std::move(l); }

  pagmo::vector_double fitness(const pagmo::vector_double& x) const;
  pagmo::vector_double batch_fitness(const pagmo::vector_double& dvs) const;
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const { return {lo_, hi_}; }
  std::string get_name() const { return name_; }
  // the ledger is not safe to share between threads
  pagmo::thread_safety get_thread_safety() const { return pagmo::thread_safety::none; }

  template <class Archive>
  void serialize(Archive& ar, unsigned) {
    ar& lo_;
    ar& hi_;
    ar& name_;
  }

 private:
  Ledger& ledger() const;
  std::vector<double> lo_, hi_;
  std::string name_;
  std::shared_ptr<Ledger> ledger_;
};

/// a problem that scores everything 0, for checking an algorithm's settings without spending budget
class NullProblem {
 public:
  NullProblem() = default;
  NullProblem(std::vector<double> lo, std::vector<double> hi) : lo_(std::move(lo)), hi_(std::move(hi)) {}
  pagmo::vector_double fitness(const pagmo::vector_double&) const { return {0.0}; }
  pagmo::vector_double batch_fitness(const pagmo::vector_double& dvs) const {
    return pagmo::vector_double(lo_.empty() ? 0 : dvs.size() / lo_.size(), 0.0);
  }
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const { return {lo_, hi_}; }

 private:
  std::vector<double> lo_, hi_;
};

}  // namespace modloco::optim::detail

PAGMO_S11N_PROBLEM_EXPORT_KEY(modloco::optim::detail::PagmoProblem)
