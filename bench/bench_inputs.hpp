// What the gait benches (eval_throughput, step_physics, engine_bench) read from their command lines: an option's
// value, a list of files, a scenario key, and a saved gait (best.json) with the scenario it was found in.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "modloco/config.hpp"
#include "modloco/files.hpp"
#include "modloco/locomotion.hpp"

namespace modloco::bench {

/// the value after option argv[i] (i moves onto it); a missing value ends the program with exit 2
inline std::string option_value(const char* program, int& i, int argc, char** argv) {
  if (i + 1 >= argc) {
    std::fprintf(stderr, "%s: %s needs a value\n", program, argv[i]);
    std::exit(2);
  }
  return argv[++i];
}

/// the arguments after argv[i] up to the next one that starts with "--" (i moves onto the last taken)
inline std::vector<std::string> option_list(int& i, int argc, char** argv) {
  std::vector<std::string> out;
  while (i + 1 < argc && std::strncmp(argv[i + 1], "--", 2) != 0) out.push_back(argv[++i]);
  return out;
}

/// a KEY=VALUE argument set on `s` as --set does (set_param throws ConfigError on a bad key or value); false,
/// with nothing set, when `kv` has no '='
inline bool set_key_value(Scenario& s, const std::string& kv) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos) return false;
  set_param(s, kv.substr(0, eq), kv.substr(eq + 1), "argument");
  return true;
}

/// a gait file: its name, the scenario of its meta.config applied over `base`, its encoding and genes
struct GaitFile {
  std::string name;
  Scenario s;
  Encoding e = Encoding::harmonic;
  std::vector<double> genes;
};

inline GaitFile read_gait_file(const std::string& f, const Scenario& base) {
  const nlohmann::json j = nlohmann::json::parse(read_file(f));
  GaitFile g{std::filesystem::path(f).filename().string(), base, Encoding::harmonic, {}};
  apply_toml(g.s, j.at("meta").at("config").get<std::string>(), f + " (meta.config)");
  g.e = parse_encoding(j.at("meta").at("encoding").get<std::string>());
  g.genes = j.at("genes").get<std::vector<double>>();
  return g;
}

}  // namespace modloco::bench
