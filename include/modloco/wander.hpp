#pragma once
/// Brownian wandering (seed §2.2.3): a random walk in the difference of the two wheels' speeds.
#include "modloco/params.hpp"
#include "modloco/rng.hpp"

namespace modloco {

/// everything that changes; part of the world file
struct WanderState {
  Rng::State rng{};
  double left = 0;    ///< left wheel rim speed (m/s)
  double right = 0;   ///< right wheel rim speed (m/s)
  double clock = 0;   ///< time since the last speed change (s)
  int periods = 0;    ///< periods since the last reversal draw
};

/// both wheels at the average speed
WanderState wander_start(const WanderParams& p, std::uint64_t seed);

/// advance by dt: each full period one wheel (chosen at random) gains `increment` and the other loses it,
/// the difference kept within +-max_difference; every `reverse_every` periods both speeds flip sign with
/// `reverse_probability`
void wander_advance(const WanderParams& p, WanderState& s, double dt);

}  // namespace modloco
