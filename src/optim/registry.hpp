#pragma once
// Algorithms by name: options parsed and checked, then a pagmo::algorithm ready to evolve one step per call.
#include <cstddef>
#include <cstdint>
#include <map>
#include <pagmo/algorithm.hpp>
#include <string>

#include "modloco/optim/problem.hpp"

namespace modloco::optim::detail {

using Options = std::map<std::string, std::string>;

struct BuiltAlgorithm {
  pagmo::algorithm algo;
  std::size_t population = 1;  ///< size of the initial population
  bool prefetch = false;  ///< evaluates one candidate at a time but generationally: record, batch, replay
};

/// throws std::invalid_argument naming the algorithm and the bad option; the algorithm has been tried once on
/// a free problem of the same bounds, so anything pagmo would refuse is refused here, before any evaluation
BuiltAlgorithm build_algorithm(const std::string& name, const Options& options, std::uint64_t seed,
                               const Problem& problem);

/// the canonical text of every option (defaults filled in): what a checkpoint compares on resume
Options effective_options(const std::string& name, const Options& options);

}  // namespace modloco::optim::detail
