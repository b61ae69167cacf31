#pragma once
/// The experiments as library functions, each `Settings -> Result`: an assembly, the quadruped gait
/// transitions, an optimisation of a gait, the evaluation of a saved gait and the one-command demo. Each writes
/// its files into its output folder (formats in docs/) and reports progress only through the callbacks it is
/// given: the library prints nothing. The command line (apps/modloco) parses its options into these settings,
/// calls, and prints the result; docs/library.md shows the same calls from a program.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "modloco/assembly.hpp"
#include "modloco/cpg/gaits.hpp"
#include "modloco/locomotion.hpp"
#include "modloco/optim/driver.hpp"
#include "modloco/params.hpp"
#include "modloco/trajectory.hpp"
#include "modloco/world.hpp"

namespace modloco {

class MpiSession;  // modloco/parallel.hpp

/// a line of text for the user (a note, a warning); the command line prints it on stderr
using NoteSink = std::function<void(const std::string& text)>;

// ---- assembly (`modloco assemble`, seed ch. 2)

/// metrics.csv of an assembly run: a header, then one row per sample
std::string assembly_metrics_csv(const AssemblyRun& run);

/// the gnuplot body of metrics.png/.svg (components, mean group size, connections per module over time)
std::string assembly_metrics_plot_script();

/// the result files of an assembly in `dir`: metrics.json, metrics.csv, with `plot` metrics.png/.svg/.gp, and
/// world.json last (so that its presence says the others are complete). Canonicalises the world first, so
/// that `--load world.json` continues with the very same bits. Returns false when gnuplot failed (the .gp is
/// left).
bool write_assembly_files(const std::filesystem::path& dir, const Scenario& s, World& world,
                          const AssemblyRun& run, bool plot);

struct AssembleSettings {
  Scenario scenario;                     ///< validated (modloco/config.hpp validate)
  std::filesystem::path out;             ///< output folder, made when missing
  std::string load;                      ///< a world file to continue for scenario.assembly.time more
                                         ///< seconds; empty: a fresh world of scenario.assembly.modules
  bool plot = true;                      ///< metrics.png/.svg through gnuplot
  std::optional<RecordSettings> record;  ///< also write trajectory.mlt (docs/viewer.md)
};

struct AssembleProgress {
  double fraction = 0;     ///< of the run, in [0, 1]
  double time = 0;         ///< the world's clock (s)
  double until = 0;        ///< when the run ends (s)
  std::size_t docks = 0;   ///< docks now
};

struct AssembleResult {
  AssemblyRun run;
  int modules = 0;
  double time = 0;        ///< the world's clock at the end (s)
  bool plotted = true;    ///< false when gnuplot failed (metrics.gp is left)
  bool recorded = false;  ///< trajectory.mlt written
};

/// run an assembly into `settings.out`: world.json, metrics.json, metrics.csv, the figure, and with `record`
/// trajectory.mlt. A world to continue is refused (WorldFileError, before anything is written) when it does
/// not load, when its step count is not its clock at this scenario's step, or when modules overlap; a world
/// made with another config is continued, with a note.
AssembleResult assemble(const AssembleSettings& settings,
                        const std::function<void(const AssembleProgress&)>& progress = {},
                        const NoteSink& note = {});

// ---- quadruped gait transitions (`modloco gaits`, seed §3.5)

struct GaitsSettings {
  Scenario scenario;           ///< validated; validate_gaits is checked too
  std::filesystem::path out;   ///< output folder, made when missing
  unsigned threads = 0;        ///< worker threads, 0 = all cores (results do not depend on it)
  bool plot = true;            ///< the fig3_*.png figures and drift.png through gnuplot
};

struct GaitsExperiment {
  cpg::GaitsResult result;
  double wall_seconds = 0;  ///< of run_gaits alone (s)
  bool plotted = true;      ///< false when a gnuplot call failed (its .gp is left)
};

/// run the transitions and write transitions.json, demo_<first>-<second>.csv, drift.csv and the figures;
/// `progress` gets the fraction done
GaitsExperiment gaits_experiment(const GaitsSettings& settings, const std::function<void(double)>& progress = {});

// ---- learning a gait (`modloco optimise`, seed ch. 4)

/// refuse an optimisation algorithm name or option set before any simulation: throws std::invalid_argument
/// with the driver's message (unknown name, unknown option, bad value). Checked on a free problem of
/// `dimension` genes.
void check_algorithm(const std::string& algo, std::size_t dimension);

struct OptimiseSettings {
  Scenario scenario;          ///< validated
  std::string group;          ///< group file, or any world file (its largest group); named in best.json
  Encoding encoding = Encoding::harmonic;
  optim::Settings optimiser;  ///< algorithm, seed, budget, options; meta_json is filled in here
  std::filesystem::path out;  ///< output folder: log.csv, best.json, checkpoint, progress.png
  bool resume = false;        ///< continue the folder's checkpoint (refused without one; a fresh run refuses one)
  unsigned jobs = 1;          ///< worker processes (per MPI rank with `mpi`); 0 refused
  /// rank 0 of several MPI ranks, or null for this machine alone; the other ranks run optim::serve_evaluations
  /// with optim::gait_problem_from_context
  MpiSession* mpi = nullptr;
};

struct OptimiseResult {
  optim::RunResult run;
  std::size_t group_modules = 0;
  std::size_t genes = 0;
  unsigned slots = 0;  ///< evaluations at once over every rank
};

/// learn a gait for a group (docs/optimisers.md). Refuses, before the folder is made, a resume without a
/// checkpoint, a fresh run over one (OutputDirError) and a group that does not load. Throws ConfigError
/// ("--jobs") for a bad worker count and ("optimise") for bad algorithm settings; optim::EvaluationLost when a
/// worker died or a signal abandoned a batch (the checkpoint holds every finished step). `on_start`, when given,
/// is told the number of evaluation slots once the workers are up.
OptimiseResult optimise_gait(const OptimiseSettings& settings,
                             const std::function<void(const optim::Progress&)>& progress = {},
                             const std::function<void(unsigned slots)>& on_start = {});

// ---- a saved gait scored again (`modloco evaluate`)

struct EvaluateSettings {
  std::string params;  ///< best.json of modloco optimise (or of the demo)
  std::string group;   ///< group file; empty: the one best.json names
  /// the scenario to evaluate in, made from the one the gait was learned in (best.json's meta.config over the
  /// defaults); the command line puts its --config and --set on top here. Empty: the learned one as it is.
  std::function<Scenario(Scenario learned)> scenario;
  /// where a group named in best.json that is neither beside best.json nor under the current folder is looked
  /// for (the command line: the installed presets); returns "" or throws when there is none. Empty: nowhere.
  std::function<std::string(const std::string& name)> shipped_group;
  /// run the gait again on the other engine (world.engine "ode" <-> "mujoco"), every check the same there
  bool cross_engine = false;
  /// with cross_engine, reject the gait when the other engine's distance differs from this one's by more than this
  /// share of it (a run rejected there counts as 0 m); negative: report both distances only (docs/mujoco.md)
  double cross_tolerance = -1;
};

struct EvaluateResult {
  Scenario scenario;  ///< the one the gait ran in
  Evaluation evaluation;
  /// with cross_engine: the other engine's name ("ode" or "mujoco") and its run of the gait
  std::string other_engine;
  Evaluation other;
};

/// the engine world.engine does not name: "mujoco" for "ode" and the other way round
std::string other_engine(const std::string& engine);

/// check best.json field by field (ConfigError naming the file and the field), load the group, run the gait
/// once with every honesty check (and, with cross_engine, once more on the other engine)
EvaluateResult evaluate_saved_gait(const EvaluateSettings& settings);

// ---- the main job in one command (`modloco demo`, docs/demo.md)

struct DemoSettings {
  Scenario scenario;          ///< validated
  std::filesystem::path out;  ///< the demo's folder: a fresh one, or one this same demo started (it continues)
  std::string algo = "sa";    ///< optimiser; check_algorithm it first. On-line: the learning method (spsa, random)
  /// the gait stage: false, the off-line optimiser (`modloco optimise`); true, on-line learning on the moving group
  /// (`modloco learn`, docs/learning.md) for the same simulated budget, its finer-step re-runs counted
  bool online = false;
  double window = 10;         ///< on-line: each parameter set is measured over this time after its blend (s)
  std::string budget;         ///< the budget as given ("20m"), kept in summary.json
  double budget_seconds = 0;  ///< the same in simulated seconds (s), > 0
  /// off-line: when the optimiser stops for the budget (docs/optimisers.md, "Budgets")
  optim::BudgetStop budget_stop = optim::BudgetStop::exact;
  unsigned jobs = 2;          ///< worker processes evaluating gaits (results do not depend on it), >= 1
  bool resume = false;        ///< only continue: refuse a folder that holds no demo
  /// the HTML replay page embedding a trajectory file's bytes (the viewer is bundled into the command line)
  std::function<std::string(std::string_view trajectory)> replay_page;
};

/// what the demo tells while it runs
struct DemoEvents {
  /// stage `index` of `count` starts (or is reused): its name and what it does
  std::function<void(int index, int count, const std::string& name, const std::string& what)> stage;
  /// within the current stage: the fraction done, a detail line and the estimated wall seconds of the stages
  /// after this one (negative: unknown)
  std::function<void(double fraction, const std::string& detail, double rest_seconds)> update;
  /// the current stage ended: how
  std::function<void(const std::string& what)> done;
  /// a note between stages
  NoteSink note;
};

struct DemoResult {
  enum class Status {
    complete,          ///< every stage ran (or was reused); summary.json written
    already_complete,  ///< the folder held a finished demo: nothing was done
    interrupted        ///< SIGINT/SIGTERM during the optimisation (or learning); rerun to continue from its checkpoint
  };
  Status status = Status::complete;
  std::string stop_reason;     ///< why no gait was learned ("" when one was)
  bool exploded = false;       ///< the assembly exploded
  std::vector<int> group;      ///< the group's module ids in the assembly
  std::string group_text;      ///< the same as text, "0 3 4"
  bool has_best = false;       ///< a learned gait was run again and recorded
  double best_distance = 0;    ///< its distance (m)
  bool best_accepted = false;  ///< it passed every honesty check
  std::string best_reason;     ///< which check refused it
  double cpu_seconds = 0;      ///< CPU seconds of every stage in timing.json (this process and earlier ones)
};

/// the demo: assembly (recorded), the largest group stood and wired, a gait learned on the budget, the best gait
/// recorded again; replay.html and summary.json. A killed demo continues from what its folder holds; the
/// result files have the same bytes either way. Refuses (OutputDirError, before anything is written) a folder
/// that holds something else or another demo, naming the options that differ.
DemoResult run_demo(const DemoSettings& settings, const DemoEvents& events = {});

}  // namespace modloco
