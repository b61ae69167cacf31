// What the sweep tests compare: a sweep's outputs that must not depend on scheduling, resuming or the number of
// workers (shared by sweep_cli_test.cpp and command_sweep_test.cpp).
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli_run.hpp"

namespace modloco::test {

inline std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> v;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) v.push_back(l);
  return v;
}

// run index -> the run's result object, from a runs.jsonl
inline std::map<std::uint64_t, std::string> results_by_run(const std::filesystem::path& runs) {
  std::map<std::uint64_t, std::string> m;
  for (const auto& l : lines_of(slurp(runs))) {
    const auto j = nlohmann::json::parse(l);
    m[j.at("run").get<std::uint64_t>()] = j.at("result").dump();
  }
  return m;
}

// the plot files (fig*) of a sweep folder
inline std::set<std::string> figure_files(const std::filesystem::path& dir) {
  std::set<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().filename().string().rfind("fig", 0) == 0) names.insert(e.path().filename().string());
  return names;
}

// aggregate.csv, every plot file (the same names, the same bytes) and every run's result
inline void expect_same_outputs(const std::filesystem::path& a, const std::filesystem::path& b) {
  EXPECT_EQ(slurp(a / "aggregate.csv"), slurp(b / "aggregate.csv"));
  const std::set<std::string> names = figure_files(a);
  for (const auto& n : names) EXPECT_EQ(slurp(a / n), slurp(b / n)) << n << " differs";
  EXPECT_EQ(names, figure_files(b));
  EXPECT_EQ(results_by_run(a / "runs.jsonl"), results_by_run(b / "runs.jsonl"));
}

}  // namespace modloco::test
