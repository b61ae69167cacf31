// Eq 3.5 oscillator parameters and the angle helpers.
#include "modloco/cpg/oscillator.hpp"

#include <sstream>
#include <stdexcept>

namespace modloco::cpg {

namespace {
[[noreturn]] void refuse(const char* what, double value, const char* need) {
  std::ostringstream o;
  o << "oscillator: " << what << " must be " << need << ", while a value of " << value << " was given";
  throw std::invalid_argument(o.str());
}
}  // namespace

OscillatorParams OscillatorParams::from(double hz, double a, double alpha, double x_ref) {
  if (!(hz > 0) || !std::isfinite(hz)) refuse("the frequency (Hz)", hz, "finite and positive");
  OscillatorParams p;
  p.tau = 1 / (2 * kPi * hz);
  p.energy = a * a;
  p.alpha = alpha;
  p.x_ref = x_ref;
  validate(p);
  return p;
}

void validate(const OscillatorParams& p) {
  if (!(p.tau > 0) || !std::isfinite(p.tau)) refuse("tau (s)", p.tau, "finite and positive");
  if (!(p.energy > 0) || !std::isfinite(p.energy)) refuse("the energy E", p.energy, "finite and positive");
  if (!(p.alpha >= 0) || !std::isfinite(p.alpha)) refuse("alpha", p.alpha, "finite and non-negative");
  if (!std::isfinite(p.x_ref)) refuse("the reference position", p.x_ref, "finite");
}

double wrap_angle(double a) {
  a = std::remainder(a, 2 * kPi);
  return a <= -kPi ? a + 2 * kPi : a;
}

double wrap_cycles(double c) {
  c = std::remainder(c, 1.0);
  return c <= -0.5 ? c + 1 : c;
}

}  // namespace modloco::cpg
