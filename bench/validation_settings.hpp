#pragma once
// The docking settings of the fast model's validation (docs/performance.md) and the scenario of one of its
// runs, and their "--flag value" command lines, shared by bench/validate_fast.cpp and
// bench/fastbias_probe.cpp.
#include <cstdint>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "modloco/config.hpp"
#include "modloco/params.hpp"

namespace modloco::bench {

struct Setting {
  const char* name;
  double d_max_cm, l_max_cm, delta_max_deg;
};

// points of the seed's Figs 2.1/2.2: its chosen setting, the tight and the loose corner, and the other d_max
inline constexpr Setting kSettings[] = {
    {"S1", 0.24, 0.4, 7},   // the seed's choice
    {"S2", 0.24, 0.2, 4},   // tight: few docks
    {"S3", 0.24, 1.0, 20},  // loose: many docks
    {"S4", 0.5, 0.6, 15},   // the other d_max
};

// reads "--flag value" pairs from argv[first] on, handing each value to its flag's reader; false on a flag it
// does not know or one without a value (the caller then prints its usage)
using FlagReaders = std::map<std::string, std::function<void(const std::string&)>>;
inline bool read_flags(int argc, char** argv, int first, const FlagReaders& readers) {
  for (int i = first; i < argc; i += 2) {
    const auto it = readers.find(argv[i]);
    if (it == readers.end() || i + 1 >= argc) return false;
    it->second(argv[i + 1]);
  }
  return true;
}

inline const Setting* find_setting(const std::string& name) {
  for (const Setting& s : kSettings)
    if (name == s.name) return &s;
  return nullptr;
}

/// an assembly of `modules` for `time` s at setting `st`, then the `key=value` overrides; validated
inline Scenario validation_scenario(const std::string& model, const Setting& st, int modules, double time,
                                    std::uint64_t seed, const std::vector<std::string>& sets) {
  Scenario s;
  s.world.model = model;
  s.assembly.modules = modules;
  s.assembly.time = time;
  s.assembly.seed = seed;
  s.dock.d_max_cm = st.d_max_cm;
  s.dock.l_max_cm = st.l_max_cm;
  s.dock.delta_max_deg = st.delta_max_deg;
  for (const std::string& kv : sets) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos) throw std::invalid_argument("--set " + kv + ": not key=value");
    set_param(s, kv.substr(0, eq), kv.substr(eq + 1), "--set");
  }
  validate(s);
  return s;
}

}  // namespace modloco::bench
