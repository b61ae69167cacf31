#pragma once
/// The nonlinear oscillator of the seed's Eq 3.5 and the harmonic oscillator of Eq 4.1.
///
/// State (x, v): x is the output (any unit, e.g. a joint angle in rad), v = tau dx/dt has the same unit. On
/// the limit cycle x = A sin(theta) + x~ and v = A cos(theta) with A = sqrt(E) and dtheta/dt = 1/tau, so the
/// frequency is nu = 1/(2 pi tau). The free functions below are the pieces of Eq 3.5; Network (network.hpp)
/// integrates many oscillators together.
#include <algorithm>
#include <cmath>

#include "modloco/types.hpp"

namespace modloco::cpg {

/// constants of one Eq 3.5 oscillator
struct OscillatorParams {
  double tau = 1 / (2 * kPi);  ///< time constant (s); frequency nu = 1/(2 pi tau); seed: 1 Hz
  double alpha = 2;            ///< attraction to the limit cycle (1); seed: 2
  double energy = 1;           ///< E, the square of the limit-cycle amplitude (x unit^2)
  double x_ref = 0;            ///< reference position x~ (x unit); seed: 0

  /// frequency nu = 1/(2 pi tau) (Hz)
  double frequency() const { return 1 / (2 * kPi * tau); }
  /// period 2 pi tau (s)
  double period() const { return 2 * kPi * tau; }
  /// limit-cycle amplitude sqrt(E) (x unit)
  double amplitude() const { return std::sqrt(energy); }
  /// parameters for frequency `hz` (Hz), amplitude `a` (x unit), attraction `alpha` and reference `x_ref`;
  /// throws std::invalid_argument like validate()
  static OscillatorParams from(double hz, double a, double alpha = 2, double x_ref = 0);
};

/// throws std::invalid_argument naming the bad value unless tau > 0, E > 0, alpha >= 0, all finite
void validate(const OscillatorParams& p);

/// amplitude estimate A = ((x - x~)^2 + v^2)^(1/2) (x unit)
inline double amplitude(const OscillatorParams& p, double x, double v) {
  return std::hypot(x - p.x_ref, v);
}

/// oscillation angle theta in (-pi, pi], defined by x - x~ = A sin(theta), v = A cos(theta) (rad)
inline double angle(const OscillatorParams& p, double x, double v) {
  return std::atan2(x - p.x_ref, v);
}

/// tau dv/dt of Eq 3.5 for a coupling sum `gamma` (x unit)
inline double tau_vdot(const OscillatorParams& p, double x, double v, double gamma) {
  const double dx = x - p.x_ref;
  return -p.alpha * (dx * dx + v * v - p.energy) / p.energy * v - dx + gamma;
}

/// the normaliser of Gamma_j: A_j, but never below `floor` sqrt(E_j). Below the floor the normalised inputs
/// fade linearly to zero instead of dividing by (nearly) zero: an oscillator at rest has no direction to pass
/// on.
inline double coupling_norm(const OscillatorParams& pj, double xj, double vj, double floor) {
  return std::max(amplitude(pj, xj, vj), floor * std::sqrt(pj.energy));
}

/// Gamma_j of Eq 3.5: (a (x_j - x~_j) + b v_j) / A_j with the guarded normaliser of coupling_norm (x unit)
inline double coupling(const OscillatorParams& pj, double xj, double vj, double a, double b, double floor) {
  return (a * (xj - pj.x_ref) + b * vj) / coupling_norm(pj, xj, vj, floor);
}

/// wrap an angle into (-pi, pi] (rad)
double wrap_angle(double a);
/// wrap a phase difference into (-1/2, 1/2] (cycles)
double wrap_cycles(double c);

/// the explicit oscillator of Eq 4.1, x = A sin(2 pi nu t + phi) + x~, used by chapter 4 in place of Eq 3.5
struct HarmonicOscillator {
  double frequency = 1;  ///< nu (Hz), the same for all oscillators of a group
  double amplitude = 0;  ///< A (x unit)
  double phase = 0;      ///< phi (rad)
  double x_ref = 0;      ///< x~ (x unit)

  /// x(t) (x unit) at time t (s)
  double position(double t) const { return amplitude * std::sin(2 * kPi * frequency * t + phase) + x_ref; }
  /// dx/dt (x unit/s)
  double velocity(double t) const {
    return 2 * kPi * frequency * amplitude * std::cos(2 * kPi * frequency * t + phase);
  }
  /// d2x/dt2 (x unit/s^2)
  double acceleration(double t) const {
    const double w = 2 * kPi * frequency;
    return -w * w * amplitude * std::sin(w * t + phase);
  }
};

}  // namespace modloco::cpg
