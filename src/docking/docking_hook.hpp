#pragma once
// Docking as a contact hook: after the engine's collision pass, the box contacts between modules are tested with
// the seed's three docking tests (seed §2.2.2) and the accepted ones are made into dock joints by the engine.
#include <vector>

#include "engine/engine.hpp"

namespace modloco {

class DockingHook {
 public:
  /// test this step's contacts in a fixed order (so results are reproducible) and dock the accepted faces at
  /// `time` (s); returns the modules of the new docks, two per dock, in the order they docked
  const std::vector<int>& on_contacts(Engine& engine, const Model& model, double time);
  const DockingStats& stats() const { return stats_; }

 private:
  std::vector<ContactReport> todo_;
  std::vector<int> docked_;
  DockingStats stats_;
};

/// world-frame centre and outward normal of a face, from the engine's body poses
void face_world(const Engine& engine, const ModuleParams& mp, int m, Face f, Vec3& centre, Vec3& normal);
/// true when modules a and b share a dock
bool directly_docked(const std::vector<Dock>& docks, int a, int b);

}  // namespace modloco
