#include "modloco/wander.hpp"

#include <algorithm>
#include <cmath>

namespace modloco {

WanderState wander_start(const WanderParams& p, std::uint64_t seed) {
  WanderState s;
  s.rng = Rng(seed).state();
  s.left = s.right = p.avg_speed;
  return s;
}

void wander_advance(const WanderParams& p, WanderState& s, double dt) {
  s.clock += dt;
  // a tolerance so that period / dt steps make exactly one period despite rounding
  while (s.clock >= p.period - 1e-9) {
    s.clock -= p.period;
    Rng rng;
    rng.set_state(s.rng);
    const double mean = (s.left + s.right) / 2;
    double half_diff = (s.left - s.right) / 2 + (rng.bernoulli(0.5) ? p.increment : -p.increment);
    half_diff = std::clamp(half_diff, -p.max_difference / 2, p.max_difference / 2);
    s.left = mean + half_diff;
    s.right = mean - half_diff;
    if (++s.periods >= p.reverse_every) {
      s.periods = 0;
      if (rng.bernoulli(p.reverse_probability)) {
        s.left = -s.left;
        s.right = -s.right;
      }
    }
    s.rng = rng.state();
  }
}

}  // namespace modloco
