#pragma once
// Internal: what a sweep needs to know about each command it can run: its seed key, its own parameters (those
// that are not scenario keys), its metrics and figure panels, and how one run is done.
#include <array>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "modloco/params.hpp"
#include "modloco/sweep.hpp"

namespace modloco::detail {

struct SweepCommandSpec {
  std::string name;
  std::string seed_key;           ///< the key each run's seed goes into
  bool seed_in_scenario = true;   ///< false: it is one of the command's own parameters
  std::vector<std::string> metrics;
  std::string flag;               ///< a boolean result key that leaves a run out of the means ("exploded"), or ""
  bool counts = false;            ///< aggregate.csv gets <metric>_n (for metrics some runs lack)
  std::array<std::pair<std::string, std::string>, 3> panels;  ///< figure panels: metric, axis label
};

/// throws std::invalid_argument for a command a sweep cannot run
const SweepCommandSpec& sweep_command_spec(const std::string& command);
/// "assemble", "optimise", "gaits" for messages
const char* sweep_command_list();

/// true when `key` is one of `command`'s own parameters (e.g. optimise.algo), not a scenario key
bool is_command_key(const std::string& command, const std::string& key);
/// the canonical text of a command parameter's value, given as TOML text (`toml_string`: it was a TOML
/// string); throws std::invalid_argument saying what is wrong. Unknown keys of the command's prefix too.
std::string canonical_command_value(const std::string& command, const std::string& key, const std::string& text,
                                    bool toml_string);
/// the value as it goes into runs.jsonl's "params" (a number for numeric keys, else a string)
nlohmann::json typed_command_value(const std::string& key, const std::string& text);
/// the command's keys that a sweep must set (e.g. optimise.group), for messages
std::vector<std::string> required_command_keys(const std::string& command);

/// check that one setting can run, before anything runs: throws ConfigError naming the key (file 0 line)
void check_command_setting(const SweepDesign& d, const Scenario& s, const std::map<std::string, std::string>& params);

/// the command's part of a task's input (params and files it needs), added next to the scenario
nlohmann::json command_task_input(const SweepDesign& d, const SweepRun& r);
/// one run: the result object recorded in runs.jsonl
nlohmann::json run_command(const std::string& command, const Scenario& s, const nlohmann::json& input);

}  // namespace modloco::detail
