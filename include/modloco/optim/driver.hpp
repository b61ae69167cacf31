#pragma once
/// Running an optimisation against a budget of simulated time, with a log, a plot, the best candidate and a
/// checkpoint after every step, so a killed run resumes to exactly the result it would have had
/// (docs/optimisers.md has the file formats and the guarantees).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "modloco/optim/problem.hpp"

namespace modloco::optim {

/// when a run stops for its budget (docs/optimisers.md, "Budgets")
enum class BudgetStop {
  step,   ///< between steps: a step (generation, level) begun inside the budget is finished, so a run overshoots
          ///< by up to one step, and the initial population is evaluated whole
  exact   ///< at the first candidate counted once the budget is spent, inside a step or the initial population;
          ///< the step's evaluations are kept in the checkpoint and a resume replays the step from them
};
/// "step" or "exact"
const char* budget_stop_name(BudgetStop b);
/// the inverse of budget_stop_name; throws std::invalid_argument for anything else
BudgetStop parse_budget_stop(std::string_view name);

struct Settings {
  std::string algo = "sa";    ///< algorithm name (optim/algorithms.hpp), e.g. "ga", "cmaes"
  std::uint64_t seed = 1;     ///< every random stream of the run derives from it
  double budget_seconds = 0;  ///< simulated seconds to spend (s), > 0; see parse_budget
  BudgetStop budget_stop = BudgetStop::exact;  ///< part of a run's identity: a resume must use the same rule
  std::map<std::string, std::string>
      options;                   ///< algorithm options, e.g. {"population", "50"}; unknown refused
  Genes initial;                 ///< optional start: the first individual (the start point of
                                 ///< random and sa); empty: every individual drawn uniformly
  std::string meta_json = "{}";  ///< a JSON object copied into best.json as "meta" (config, version,
                                 ///< group...); not compared on resume
  bool handle_signals = true;    ///< catch SIGINT/SIGTERM during the run: finish the step, write the
                                 ///< checkpoint, return interrupted (a second signal kills as usual)
  bool lock_folder = true;       ///< hold out_dir's RunLock during the run (one run at a time in a folder);
                                 ///< false for a caller that already holds it (the demo)
  std::function<void(const std::string&)>
      note;                      ///< told, before a fresh run starts, when the budget is less than the initial
                                 ///< population's nominal cost (minimum_budget; that population is evaluated
                                 ///< whole whatever the budget); empty: not told
};

/// what the progress callback gets after every step
struct Progress {
  double fraction = 0;                ///< share of the budget used, in [0, 1]
  std::uint64_t step = 0;             ///< steps done (0: the initial population)
  std::uint64_t evaluations = 0;      ///< evaluations so far
  double sim_seconds = 0;             ///< simulated seconds so far (s)
  double best_fitness = 0;            ///< best fitness so far
  double current_fitness = 0;         ///< the algorithm's current point or population best
  std::optional<double> temperature;  ///< annealing only
};

enum class RunStatus {
  complete,     ///< the budget is spent
  interrupted,  ///< SIGINT/SIGTERM: stopped after a step with its checkpoint written; resume to continue
  stalled       ///< the algorithm made no evaluation in 1000 steps in a row (e.g. pagmo's own tolerances)
};

struct RunResult {
  RunStatus status = RunStatus::complete;
  bool resumed = false;
  std::uint64_t steps = 0;
  std::uint64_t evaluations = 0;
  double sim_seconds = 0;
  Genes best_genes;
  Evaluation best;  ///< fitness, info and cost of the best candidate
  std::uint64_t best_at_evaluation = 0;
  double best_at_seconds = 0;
  std::uint64_t unused_prefetch = 0;  ///< candidates evaluated ahead that the algorithm never asked for
  bool plotted = false;               ///< false when gnuplot is missing or failed (the .gp script is left)
  std::string lock_note;              ///< "took over the lock left by ..." when a dead run's lock was taken over
  bool cut = false;                   ///< BudgetStop::exact: the budget ran out inside a step (or the initial
                                      ///< population); `steps` counts the finished steps only
};

/// Run `settings.algo` on `problem`, evaluating through `evaluator` (which must evaluate the same problem),
/// writing into `out_dir`: log.csv, progress.png/.svg/.gp, best.json and checkpoint. `resume`: continue from
/// out_dir's checkpoint (the algorithm, seed, options, problem name and bounds must match; the budget may be
/// larger). A fresh run refuses a folder that already holds a checkpoint. Throws std::invalid_argument for
/// bad settings (before any evaluation), std::runtime_error for a failed evaluation or unusable files.
RunResult run_optimisation(const Problem& problem, BatchEvaluator& evaluator, const Settings& settings,
                           const std::filesystem::path& out_dir, bool resume,
                           const std::function<void(const Progress&)>& progress = {});

/// the nominal simulated seconds of the initial population (population size x Problem::sim_seconds), which every
/// fresh run of these settings evaluates whatever its budget (docs/optimisers.md, "Budgets"; evaluations may cost
/// more or less than Problem::sim_seconds). Throws std::invalid_argument for bad settings, as run_optimisation does.
double minimum_budget(const Problem& problem, const Settings& settings);

/// simulated-time budgets: "600s", "90m", "5h", "2d", "1.5h" or bare seconds "600"; returns seconds.
/// Throws std::invalid_argument for anything else, zero or negative.
double parse_budget(std::string_view text);

/// "2 h 05 min", "37 s": a duration for progress lines and ETAs
std::string format_duration(double seconds);

}  // namespace modloco::optim
