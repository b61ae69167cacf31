#pragma once
// Each subcommand lives in its own cmd_*.cpp and registers itself here.
#include <CLI/CLI.hpp>
#include <functional>
#include <optional>
#include <string>

#include "modloco/parallel.hpp"
#include "modloco/params.hpp"

namespace modloco::cli {

/// exit codes: 0 ok, 1 run failed (exploded, rejected, worker lost), 2 bad input
inline constexpr int kExitOk = 0;
inline constexpr int kExitFailed = 1;
inline constexpr int kExitBadInput = 2;

/// a subcommand's action runs after parsing and returns the exit code
using Action = std::function<int()>;

/// flags that every simulating command shares: --config FILE and --set key=value (repeatable)
struct ScenarioFlags {
  std::string config_file;
  std::vector<std::string> sets;
  void add_to(CLI::App* app);
  /// defaults, then the file, then --set, then the command's own overrides; throws ConfigError
  Scenario build(const std::function<void(Scenario&)>& overrides = {}) const;
  /// the same on top of `base` instead of the defaults
  Scenario build_from(Scenario base, const std::function<void(Scenario&)>& overrides = {}) const;
};

void add_config_command(CLI::App& app, Action& action);
void add_assemble_command(CLI::App& app, Action& action);
void add_gaits_command(CLI::App& app, Action& action);
void add_view_command(CLI::App& app, Action& action);
void add_group_command(CLI::App& app, Action& action);
void add_sweep_command(CLI::App& app, Action& action);
void add_optimise_command(CLI::App& app, Action& action);
void add_demo_command(CLI::App& app, Action& action);

/// under mpirun/srun, join the MPI session (into `mpi`); outside them, leave `mpi` empty. False when this
/// modloco was built without MPI but started on several ranks: rank 0 has said so on stderr, naming `command`.
bool join_mpi(const char* command, std::optional<MpiSession>& mpi);

/// progress on stderr when it is a terminal: "label  45%  t=135/300 s  ETA 0:40"
class Progress {
 public:
  explicit Progress(std::string label);
  void update(double fraction, const std::string& detail = {});
  void done();

 private:
  std::string label_;
  bool tty_;
  double start_;
  double last_ = -1;
};

}  // namespace modloco::cli
