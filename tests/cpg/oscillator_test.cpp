// The Eq 3.5 oscillator against its analytic limit cycle, the phase estimator, the guarded Gamma and Eq 4.1.
#include "modloco/cpg/oscillator.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "modloco/cpg/network.hpp"

using namespace modloco;
using namespace modloco::cpg;

namespace {

// times of upward crossings of x = x~, linearly interpolated between steps
std::vector<double> upward_crossings(Network& n, std::size_t i, double duration) {
  std::vector<double> t;
  double prev = n.x(i) - n.params(i).x_ref;
  const auto steps = static_cast<int>(std::lround(duration / n.settings().step));
  for (int k = 0; k < steps; ++k) {
    const double t0 = n.time();
    EXPECT_TRUE(n.step());
    const double cur = n.x(i) - n.params(i).x_ref;
    if (prev < 0 && cur >= 0) t.push_back(t0 + n.settings().step * prev / (prev - cur));
    prev = cur;
  }
  return t;
}

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(nothing thrown)";
}

}  // namespace

struct LimitCycleCase {
  double hz, amplitude, alpha, x_ref;
  double x0, v0;  // starting state, relative to x~ and in units of the amplitude
};

class LimitCycle : public ::testing::TestWithParam<LimitCycleCase> {};

// any start but the fixed point converges to amplitude sqrt(E) and frequency 1/(2 pi tau)
TEST_P(LimitCycle, ReachesAmplitudeSqrtEAndFrequencyNu) {
  const LimitCycleCase& c = GetParam();
  const OscillatorParams p = OscillatorParams::from(c.hz, c.amplitude, c.alpha, c.x_ref);
  EXPECT_NEAR(p.frequency(), c.hz, 1e-12);
  EXPECT_NEAR(p.amplitude(), c.amplitude, 1e-12);
  Network n;
  n.add_oscillator(p, c.x_ref + c.x0 * c.amplitude, c.v0 * c.amplitude);
  ASSERT_TRUE(n.advance(15.0));
  EXPECT_NEAR(n.amplitude(0), c.amplitude, 1e-6 * c.amplitude);
  EXPECT_NEAR(n.beta(0), 0, 1e-6);
  const std::vector<double> up = upward_crossings(n, 0, 5.0 / c.hz);
  ASSERT_GE(up.size(), 4u);
  const double period = (up.back() - up.front()) / static_cast<double>(up.size() - 1);
  EXPECT_NEAR(period, 1 / c.hz, 1e-6 / c.hz);
}

INSTANTIATE_TEST_SUITE_P(Starts, LimitCycle,
                         ::testing::Values(LimitCycleCase{1, 0.2618, 2, 0, 0.01, 0},   // from almost rest
                                           LimitCycleCase{1, 0.2618, 2, 0, 3, 0},      // far outside
                                           LimitCycleCase{1, 0.2618, 2, 0.3, 0, 0.5},  // inside, offset x~
                                           LimitCycleCase{1, 0.2618, 2, 0, -2, 2},     // outside, mixed
                                           LimitCycleCase{0.5, 2.0, 1, -1, 0.2, -0.1},
                                           LimitCycleCase{2.5, 0.05, 5, 0, 1.5, 1.5}));

// on the limit cycle x = A sin(2 pi nu t + phi) + x~; phase() recovers phi at any time
TEST(Oscillator, PhaseEstimatorMatchesAKnownSine) {
  const OscillatorParams p = OscillatorParams::from(1.3, 0.4, 2, 0.1);
  for (double phi : {0.0, 1.0, -2.5, 3.0}) {
    Network n;
    n.add_oscillator(p, p.x_ref + p.amplitude() * std::sin(phi), p.amplitude() * std::cos(phi));
    ASSERT_TRUE(n.advance(3.37));
    const double t = n.time();
    const double w = 2 * kPi * p.frequency();
    EXPECT_NEAR(n.x(0), p.amplitude() * std::sin(w * t + phi) + p.x_ref, 1e-7);
    EXPECT_NEAR(n.v(0) / p.tau, p.amplitude() * w * std::cos(w * t + phi), 1e-6);
    EXPECT_NEAR(wrap_angle(n.phase(0) - phi), 0, 1e-7);
    EXPECT_NEAR(wrap_angle(n.angle(0) - (w * t + phi)), 0, 1e-7);
    // on the limit cycle the acceleration is that of the sine, and nothing couples
    EXPECT_NEAR(n.acceleration(0), -w * w * (n.x(0) - p.x_ref), 1e-6);
    EXPECT_EQ(n.coupling_sum(0), 0);
  }
}

// alpha = 0 leaves Eq 3.2, the harmonic oscillator: the same as Eq 4.1 from the same start
TEST(Oscillator, WithoutAttractionItIsTheHarmonicOscillatorOfEq41) {
  HarmonicOscillator h{0.8, 0.3, 0.7, -0.2};
  OscillatorParams p = OscillatorParams::from(h.frequency, h.amplitude, 0, h.x_ref);
  p.energy = 1;  // with alpha = 0 the energy does not matter: the amplitude is set by the start alone
  Network n;
  n.add_oscillator(p, h.position(0), h.velocity(0) * p.tau);
  for (int k = 0; k < 5; ++k) {
    ASSERT_TRUE(n.advance(0.9));
    EXPECT_NEAR(n.x(0), h.position(n.time()), 1e-7);
    EXPECT_NEAR(n.v(0) / p.tau, h.velocity(n.time()), 1e-6);
    EXPECT_NEAR(n.acceleration(0), h.acceleration(n.time()), 1e-5);
  }
  const double t = 0.3, d = 1e-5;
  EXPECT_NEAR((h.position(t + d) - h.position(t - d)) / (2 * d), h.velocity(t), 1e-6);
  EXPECT_NEAR((h.velocity(t + d) - h.velocity(t - d)) / (2 * d), h.acceleration(t), 1e-5);
}

TEST(Oscillator, NormalisedCouplingIsGuardedAtZeroAmplitude) {
  const OscillatorParams p = OscillatorParams::from(1, 2.0, 2, 0.5);  // sqrt(E) = 2
  // above the floor: the inputs are normalised, so the size of x_j and v_j does not matter
  EXPECT_NEAR(coupling(p, 0.5 + 3, 4, 0.7, 0.2, 1e-6), (0.7 * 3 + 0.2 * 4) / 5.0, 1e-15);
  EXPECT_NEAR(coupling(p, 0.5 + 30, 40, 0.7, 0.2, 1e-6), (0.7 * 3 + 0.2 * 4) / 5.0, 1e-15);
  // at rest: no direction, no coupling, and no division by zero
  EXPECT_EQ(coupling(p, 0.5, 0, 0.7, 0.2, 1e-6), 0.0);
  // below floor sqrt(E) = 2e-6 the value fades linearly
  EXPECT_NEAR(coupling(p, 0.5 + 1e-7, 0, 1, 0, 1e-6), 1e-7 / 2e-6, 1e-8);  // 0.5 + 1e-7 - 0.5 rounds
  EXPECT_NEAR(coupling_norm(p, 0.5 + 1e-9, 0, 1e-6), 2e-6, 1e-18);

  // in a network: a source at rest passes nothing on, and its driven partner stays finite
  Network n;
  n.add_oscillator(p, 0.5, 0);
  n.add_oscillator(p, 0.5 + 2, 0);
  n.add_link(1, 0, LinkType::forward, 1.5, -0.5);
  EXPECT_EQ(n.coupling_sum(1), 0.0);
  ASSERT_TRUE(n.advance(1.0));
  EXPECT_TRUE(std::isfinite(n.x(1)));
  EXPECT_EQ(n.x(0), 0.5);  // x~ with v = 0 is a fixed point of Eq 3.5
}

TEST(Oscillator, BadParametersAreRefusedNamingTheValue) {
  OscillatorParams p;
  p.tau = 0;
  EXPECT_NE(message_of([&] { validate(p); }).find("tau"), std::string::npos);
  p.tau = -1;
  EXPECT_NE(message_of([&] { validate(p); }).find("-1"), std::string::npos);
  p = {};
  p.energy = 0;
  EXPECT_NE(message_of([&] { validate(p); }).find("energy E"), std::string::npos);
  p.energy = -2;
  EXPECT_THROW(validate(p), std::invalid_argument);
  p = {};
  p.alpha = -0.1;
  EXPECT_NE(message_of([&] { validate(p); }).find("alpha"), std::string::npos);
  p = {};
  p.x_ref = std::nan("");
  EXPECT_THROW(validate(p), std::invalid_argument);
  EXPECT_NE(message_of([] { OscillatorParams::from(0, 1); }).find("frequency"), std::string::npos);
  EXPECT_NE(message_of([] { OscillatorParams::from(1, 0); }).find("energy"), std::string::npos);
  Network n;
  OscillatorParams bad;
  bad.tau = -3;
  EXPECT_THROW(n.add_oscillator(bad, 0, 1), std::invalid_argument);
  EXPECT_EQ(n.size(), 0u);
}

TEST(Oscillator, WrapHelpers) {
  EXPECT_NEAR(wrap_angle(3 * kPi), kPi, 1e-12);
  EXPECT_NEAR(wrap_angle(-kPi), kPi, 1e-12);
  EXPECT_NEAR(wrap_angle(0.5 + 4 * kPi), 0.5, 1e-12);
  EXPECT_NEAR(wrap_cycles(0.75), -0.25, 1e-15);
  EXPECT_NEAR(wrap_cycles(-0.5), 0.5, 1e-15);
  EXPECT_NEAR(wrap_cycles(2.1), 0.1, 1e-12);
}
