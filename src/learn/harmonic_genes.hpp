// The harmonic genome as the on-line learner moves in it (docs/learning.md, "Methods"): genes in [0, 1], three per
// oscillator (amplitude, phase, offset: decode), the phase a circle. Shared by the learner and the step-physics
// bench, which draws neighbours of a gait as the learner's random search does.
#pragma once

#include <cmath>
#include <cstddef>

namespace modloco::harmonic_genes {

inline bool is_phase(std::size_t gene) { return gene % 3 == 1; }
inline bool is_amplitude(std::size_t gene) { return gene % 3 == 0; }
/// a phase gene moved by any amount, back onto [0, 1)
inline double wrap(double x) { return x - std::floor(x); }
/// any other gene moved by any amount, mirrored back into [0, 1]
inline double reflect(double x) {
  x = std::fmod(std::abs(x), 2.0);
  return x > 1 ? 2 - x : x;
}
/// gene `gene` moved to x, put back into its range: wrapped if a phase, reflected otherwise (the random search's step)
inline double into_range(std::size_t gene, double x) { return is_phase(gene) ? wrap(x) : reflect(x); }

}  // namespace modloco::harmonic_genes
