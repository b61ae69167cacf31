#pragma once
/// Assembled groups (seed ch. 4): taking a group out of an assembled world, and standing it on the ground
/// without its wheels (seed §4.5: the wheel bodies do not exist at all, rather than being disabled).
///
/// A group is stored as an ordinary world file (io/world_file.hpp) holding only the group's modules, renumbered
/// 0..n-1, and the docks among them.
#include <vector>

#include "modloco/world.hpp"

namespace modloco {

/// the modules of each connected group of a world's dock graph, largest first (ties: lowest module id first)
std::vector<std::vector<int>> world_groups(const WorldState& w);

/// the sub-world of the listed modules (renumbered in the order given) and the docks among them
WorldState sub_world(const WorldState& w, const std::vector<int>& modules);

/// the modules of the longest simple path in the dock graph of the listed group (a tree: two breadth-first
/// searches); ties are broken by the lowest module ids, so the result is reproducible
std::vector<int> longest_path(const WorldState& w, const std::vector<int>& group);

/// the group ready for locomotion: wheels removed, every module in mode 2 holding its joints where they are,
/// velocities zero, moved so that its centre of mass is above the origin and its lowest box corner rests on the
/// ground (z = 0), time and steps reset
WorldState stand_group(const ModuleParams& m, const WorldState& group);

/// the number of docks of each module in a group (its degree in the dock graph)
std::vector<int> dock_degrees(const WorldState& group);

/// true if the group's dock graph is connected and has no cycle (n - 1 docks for n modules)
bool is_tree(const WorldState& group);

}  // namespace modloco
