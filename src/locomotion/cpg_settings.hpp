#pragma once
// The oscillator settings of locomotion, built from the scenario's cpg.* keys in one place so that every key
// reaches the network: the networks of an evaluated gait step at the physics step, not at cpg.step.
#include <string>

#include "modloco/cpg/network.hpp"
#include "modloco/params.hpp"

namespace modloco {

/// everything a locomotion network takes from the cpg.* keys
struct LocomotionCpg {
  cpg::NetworkSettings network;  ///< integration; network.step is the physics step (cpg.step is not used)
  cpg::AdaptParams adapt;        ///< adaptive links (phase encoding), their rule from cpg.adapt_rule
  double alpha = 2;              ///< cpg.alpha, attraction to the limit cycle (1)
  std::string link_type = "c";   ///< cpg.link_type of the adaptive links, parsed where they are made (phase
                                 ///< encoding only: other encodings never read it)
  double feedback_yaw = 0;       ///< cpg.feedback_yaw, the closed loop's gain of the yaw oscillators (rad/s)
  double feedback_pitch = 0;     ///< cpg.feedback_pitch, the same of the pitch oscillators (rad/s)
};

/// the settings of a locomotion network stepping at `step` (s); throws std::invalid_argument for a cpg.adapt_rule
/// that is not "seed" or "phase"
LocomotionCpg locomotion_cpg(const CpgParams& c, double step);

}  // namespace modloco
