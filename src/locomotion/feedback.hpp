#pragma once
// The closed loop of locomotion (docs/locomotion.md, "Sensory feedback"): Tegotae-style local load feedback
// (Owaki et al. 2013) from each module's ground contact into the phase of its two oscillators, shared by off-line
// evaluation (gait.cpp) and on-line learning (src/learn) so that the two run the same law.
#include <cmath>
#include <cstddef>

#include "locomotion/cpg_settings.hpp"
#include "modloco/controller.hpp"
#include "modloco/world.hpp"

namespace modloco::detail {

/// dpsi_k/dt = 2 pi nu - sigma_k N_k cos(psi_k): the feedback's part of the rate, integrated by the caller once per
/// physics step (explicit Euler). N_k is 1 while the short part of oscillator k's module touched the ground in the
/// last collision pass, else 0; sigma_k is cpg.feedback_yaw for axis 0 and cpg.feedback_pitch for axis 1.
struct PhaseFeedback {
  double yaw = 0;    ///< sigma of the yaw oscillators (rad/s)
  double pitch = 0;  ///< sigma of the pitch oscillators (rad/s)

  explicit PhaseFeedback(const LocomotionCpg& c) : yaw(c.feedback_yaw), pitch(c.feedback_pitch) {}
  /// false: open loop, and nothing of this runs (the open-loop results stay bit for bit what they were)
  bool on() const { return yaw != 0 || pitch != 0; }
  /// the feedback term of oscillator k = 2 m + axis at phase psi (rad) in world w (rad/s)
  double rate(const World& w, std::size_t k, double psi) const {
    const double sigma = k % 2 ? pitch : yaw;
    if (sigma == 0) return 0;
    const bool loaded = Observation(w, static_cast<int>(k / 2)).touches_ground(Part::short_part);
    return loaded ? -sigma * std::cos(psi) : 0;
  }
};

}  // namespace modloco::detail
