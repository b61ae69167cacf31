#pragma once
// The honesty checks of a moving group (docs/locomotion.md, "Honest fitness"), as pieces that both the off-line
// evaluation (gait.cpp) and on-line learning (src/learn) call, so that the two cannot drift apart.
#include <string>

#include "modloco/locomotion.hpp"
#include "modloco/world.hpp"

namespace modloco::detail {

/// the scenario a group moves in: locomotion.solver and locomotion.arena_radius in force, and no docking (the group
/// keeps its shape: no new docks among its own modules)
Scenario moving_scenario(const Scenario& base);

/// follows a moving group step by step and keeps the largest of each honesty measure in an Evaluation
struct HonestyMeter {
  double z0 = 0;        ///< settled height of the centre of mass the rise is measured from (m)
  double airborne = 0;  ///< how long no box has touched the ground, up to the last observed step (s)

  /// take the measures of the step `w` has just made into ev's max_* fields and solver_messages
  void observe(const World& w, Evaluation& ev);
};

/// the first honesty check that the measures in `ev` fail, as the sentence gait.cpp gives as its reason; empty
/// when every check passes. The explosion and the finer-step re-runs are not among them (the caller's).
std::string honesty_verdict(const Evaluation& ev, const LocomotionParams& L);

}  // namespace modloco::detail
