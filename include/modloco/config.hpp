#pragma once
/// Scenario files (TOML): loading with errors that name file, line and key; overrides; canonical dump; hash.
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "modloco/params.hpp"

namespace modloco {

/// a refused configuration: what() is the whole message, `file:line: key: problem (allowed ...)`
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string file, int line, std::string key, const std::string& problem);
  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& key() const { return key_; }

 private:
  std::string file_;
  int line_;
  std::string key_;
};

/// one entry of the parameter table
struct ParamInfo {
  std::string key;    ///< dotted TOML key, e.g. "dock.l_max_cm"
  std::string type;   ///< "float", "integer", "bool" or "string"
  double min, max;    ///< allowed closed range for numbers
  std::string unit;   ///< unit, "" for none
  std::string doc;    ///< one line
};

/// every known parameter, in canonical order
const std::vector<ParamInfo>& parameter_table();

/// apply a TOML document over `s`; `source` names it in messages
void apply_toml(Scenario& s, std::string_view text, const std::string& source);
/// read a TOML file and apply it over `s`
void apply_toml_file(Scenario& s, const std::filesystem::path& file);
/// set one key from text ("0.5", "true", "12"), as a command-line flag does; `source` names the flag
void set_param(Scenario& s, std::string_view key, std::string_view value, const std::string& source);
/// read one key's value as text (canonical form)
std::string get_param(const Scenario& s, std::string_view key);
/// check cross-parameter constraints (e.g. the step against the period); throws ConfigError
void validate(const Scenario& s);

/// the effective scenario as TOML, with units and ranges as comments: every key, except that the keys added after
/// the config hash was defined (cpg.adapt_rule, cpg.feedback_yaw, cpg.feedback_pitch, locomotion.phase_genome,
/// world.engine) appear only when set away from their default, so the files of a run that leaves them alone keep
/// their bytes; parameters_markdown() lists them all
std::string dump_toml(const Scenario& s);
/// parameter table as a Markdown table (docs/parameters.md)
std::string parameters_markdown();
/// 16 hex digits identifying every parameter value (FNV-1a of the canonical dump without comments). Keys added
/// after the hash was defined count only when set away from their default (as in dump_toml), so a scenario that
/// leaves them alone keeps the hash it had before they existed.
std::string config_hash(const Scenario& s);

}  // namespace modloco
