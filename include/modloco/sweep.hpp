#pragma once
/// Parameter sweeps (seed §2.2.2, Figs 2.1/2.2): the Cartesian product of listed parameters x repetitions,
/// run by local worker processes or MPI ranks, recorded one self-checking line per run, resumable after any
/// kill, aggregated and plotted identically whatever the scheduling. File formats: docs/sweeps.md.
/// The runs go through the task farm of modloco/parallel.hpp.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "modloco/files.hpp"
#include "modloco/parallel.hpp"
#include "modloco/params.hpp"
#include "modloco/run_lock.hpp"

namespace modloco {

/// one swept parameter: a registry key and its values in canonical text (as `get_param` writes them)
struct SweepAxis {
  std::string key;
  std::vector<std::string> values;
  int line = 0;  ///< line of the sweep file that lists it
};

/// which axes a figure uses: x axis, one curve per value of `curves`, one figure per combination of `figures`
struct SweepPlotSpec {
  std::string x;                     ///< "" when there is nothing to plot
  std::string curves;                ///< "" for a single curve
  std::vector<std::string> figures;  ///< the remaining axes
};

/// a loaded sweep file
struct SweepDesign {
  std::string source;           ///< the file it came from (messages, sweep.json)
  std::string text;             ///< its whole text, copied into the output folder
  std::string command;          ///< "assemble", "optimise" or "gaits"
  std::uint64_t seed = 1;       ///< sweep seed; run i's seed is sweep_run_seed(seed, i)
  int repetitions = 1;          ///< runs per setting
  Scenario base;                ///< defaults, then [sweep].scenario, then [base]
  /// the command's own parameters that are not scenario keys (optimise: optimise.algo, optimise.budget,
  /// optimise.group, optimise.encoding, optimise.option.<name>), canonical text, from [base]
  std::map<std::string, std::string> command_base;
  /// files the runs need, by the name the sweep file gives (optimise.group values), with their text: they
  /// travel inside each task, so workers read no file
  std::map<std::string, std::string> files;
  std::vector<SweepAxis> axes;  ///< in the order of the file; the last varies fastest
  SweepPlotSpec plot;
  std::string fingerprint;  ///< 16 hex digits over everything that changes results (not the plot spec)

  std::size_t settings() const;  ///< product of the axis sizes (1 with no axes)
  std::size_t runs() const { return settings() * static_cast<std::size_t>(repetitions); }
  /// index into each axis's values of setting `setting` (row-major, the last axis fastest)
  std::vector<std::size_t> coordinates(std::size_t setting) const;
};

/// the key whose value is derived per run ("assembly.seed" for assemble, "gaits.seed" for gaits,
/// "optimise.seed" for optimise: the optimiser's seed); throws std::invalid_argument for an unknown command
std::string sweep_seed_key(const std::string& command);

/// parse a sweep file's text; throws ConfigError naming file, line and key
SweepDesign parse_sweep(const std::string& text, const std::string& source);
/// read and parse a sweep file; throws ConfigError (also when it cannot be read)
SweepDesign load_sweep(const std::filesystem::path& file);

/// the seed of run `index` of a sweep seeded `sweep_seed`: a function of those two only, so a run's result
/// does not depend on which worker ran it, when, or what ran before
std::uint64_t sweep_run_seed(std::uint64_t sweep_seed, std::uint64_t index);

/// one run of a sweep
struct SweepRun {
  std::uint64_t index = 0;
  std::size_t setting = 0;
  int repetition = 0;
  std::uint64_t seed = 0;
  Scenario scenario;  ///< base + this setting's values + the run's seed, validated
  /// the command's own parameters (SweepDesign::command_base + this setting's values, and the seed when it
  /// is not a scenario key)
  std::map<std::string, std::string> params;
};

/// run `index` (< runs()); throws std::out_of_range beyond
SweepRun sweep_run(const SweepDesign& d, std::uint64_t index);

/// a worker's job: input is sweep_task_input(), output the run's result as compact JSON. Throws
/// std::runtime_error when the input is damaged or the scenario does not read back to the same hash.
std::string run_sweep_task(const std::string& input);
std::string sweep_task_input(const SweepDesign& d, const SweepRun& r);

/// one validated line of runs.jsonl
struct SweepRecord {
  std::uint64_t run = 0;
  std::string line;                                    ///< the whole line, without its newline
  std::vector<std::pair<std::string, double>> values;  ///< the command's numeric metrics
  bool exploded = false;
};

/// the line recorded for a finished run: `{..."check":"<16 hex>"}`, the check being FNV-1a of the text
/// before `,"check"`; `task_output` is what run_sweep_task returned, `worker` where it ran
/// (FarmResult::where)
std::string encode_sweep_record(const SweepDesign& d, const SweepRun& r, const std::string& task_output,
                                const std::string& worker);
/// a line back, or nullopt with `why` set when it is cut short, damaged or from another sweep
std::optional<SweepRecord> decode_sweep_record(const SweepDesign& d, const std::string& line,
                                               std::string* why = nullptr);

/// metrics aggregated per setting, in this order (docs/sweeps.md); a metric a run lacks (JSON null, e.g. the
/// mean transition time of a gaits run in which nothing converged) is left out of that setting's statistics
const std::vector<std::string>& sweep_metric_names(const std::string& command);

/// aggregate.csv from records sorted by run index (any other order gives the same bytes: it sorts them)
std::string sweep_aggregate_csv(const SweepDesign& d, std::vector<const SweepRecord*> records);

/// write the figures (fig*.dat, fig*.gp, fig*.png, fig*.svg) into `dir`; returns the names written, empty
/// when the spec has no x axis or its values are not numbers. `gnuplot_ok` is false when gnuplot failed.
std::vector<std::string> write_sweep_plots(const SweepDesign& d, std::vector<const SweepRecord*> records,
                                           const std::filesystem::path& dir, bool* gnuplot_ok = nullptr);

/// a folder that cannot take this sweep (another sweep's results, not empty): bad input, exit 2 (a folder
/// another run holds is refused with RunLockError)
class SweepFolderError : public OutputDirError {
 public:
  using OutputDirError::OutputDirError;
};

/// an output folder of a sweep: sweep.json + sweep.toml, runs.jsonl, aggregate.csv, figures; held under an
/// RunLock while open
class SweepStore {
 public:
  /// create or reopen; refuses (SweepFolderError) another sweep's folder, a non-empty non-sweep folder and a
  /// folder another process holds. Damaged lines are dropped (the file rewritten atomically without them).
  SweepStore(const std::filesystem::path& dir, const SweepDesign& d);
  ~SweepStore();
  SweepStore(const SweepStore&) = delete;
  SweepStore& operator=(const SweepStore&) = delete;

  bool done(std::uint64_t run) const;
  std::size_t done_count() const { return records_.size(); }
  /// the recorded runs, by run index
  std::vector<const SweepRecord*> records() const { return sorted(); }
  /// notes about what was found on opening (dropped lines, a different program version)
  const std::vector<std::string>& notes() const { return notes_; }
  /// append one line and fsync it; the record must decode
  void append(const std::string& line);
  /// rewrite aggregate.csv atomically from what is recorded
  void write_aggregate() const;
  /// figures of what is recorded; see write_sweep_plots
  std::vector<std::string> write_plots(bool* gnuplot_ok = nullptr) const;
  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
  const SweepDesign& design_;
  std::optional<RunLock> lock_;
  int append_fd_ = -1;
  std::map<std::uint64_t, SweepRecord> records_;
  std::vector<const SweepRecord*> sorted() const;
  std::vector<std::string> notes_;
};

/// what a sweep invocation did
struct SweepOutcome {
  std::size_t runs = 0;          ///< in the design
  std::size_t already = 0;       ///< found recorded on start
  std::size_t done = 0;          ///< recorded by this invocation
  std::size_t exploded = 0;      ///< recorded runs flagged exploded (all of them, not only this invocation's)
  std::vector<FarmResult> lost;  ///< lost or failed runs (the sweep stopped dispatching after the first)
  bool interrupted = false;      ///< SweepOptions::stop said so; `lost` then holds the runs cancelled
  std::vector<std::string> figures;
  bool gnuplot_ok = true;
};

struct SweepProgress {
  std::size_t done = 0, todo = 0;  ///< this invocation
  std::size_t recorded = 0, runs = 0;
  std::size_t running = 0;
};

struct SweepOptions {
  bool plots = true;
  double aggregate_interval = 30;  ///< rewrite aggregate.csv at most this often while running (s)
  std::function<void(const SweepProgress&)> progress;
  std::function<bool()> stop;  ///< polled: true stops dispatching (e.g. after SIGINT)
};

/// run the missing runs of `d` into `store` over `backends`, then aggregate and plot
SweepOutcome run_sweep(const SweepDesign& d, SweepStore& store, const std::vector<FarmBackend*>& backends,
                       const SweepOptions& o = {});

}  // namespace modloco
