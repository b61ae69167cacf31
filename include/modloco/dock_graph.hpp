#pragma once
/// The dock graph: which face of which module holds which, since when; groups and the seed's three metrics.
#include <vector>

#include "modloco/module.hpp"
#include "modloco/types.hpp"

namespace modloco {

/// one end of a dock
struct FaceRef {
  int module = -1;
  Face face = Face::short_front;
};

/// a dock between two modules' faces; `a` is the lower module id
struct Dock {
  FaceRef a, b;
  double time = 0;  ///< simulated time at which it formed (s)
  Pose rel;         ///< pose of b's part in a's part frame when it formed (rebuilds the joint on load)
};

/// the seed's metrics (§2.2.2 list) and a few more, for `n` modules
struct AssemblyMetrics {
  int components = 0;                      ///< connected components, singletons included
  double mean_group_size = 0;              ///< modules / components
  double mean_connections_per_module = 0;  ///< 2 docks / modules
  int docks = 0;                           ///< docks in the graph
  int largest_group = 0;                   ///< modules in the largest component
  int singletons = 0;                      ///< modules with no dock
  double mean_docked_group_size = 0;       ///< mean size of components of two or more (0 when none)
};

/// groups (connected components) as module id lists: largest first, ties by smallest id
std::vector<std::vector<int>> groups(int modules, const std::vector<Dock>& docks);

AssemblyMetrics assembly_metrics(int modules, const std::vector<Dock>& docks);

}  // namespace modloco
