// Oscillator networks: the GSL integration against a reference, links, adaptive updates, epochs, determinism.
#include "modloco/cpg/network.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "modloco/rng.hpp"

using namespace modloco;
using namespace modloco::cpg;

namespace {

const OscillatorParams kLeg = OscillatorParams::from(1, 15 * kPi / 180, 2, 0);

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(nothing thrown)";
}

// Eq 3.5 for a network with constant weights, written out independently of Network
struct Reference {
  std::vector<OscillatorParams> p;
  struct L {
    std::size_t i, j;
    double aij, bij, aji, bji;
  };
  std::vector<L> links;
  std::vector<double> deriv(const std::vector<double>& y) const {
    std::vector<double> g(p.size(), 0.0), d(y.size());
    for (const L& l : links) {
      g[l.i] += coupling(p[l.j], y[2 * l.j], y[2 * l.j + 1], l.aij, l.bij, 1e-6);
      g[l.j] += coupling(p[l.i], y[2 * l.i], y[2 * l.i + 1], l.aji, l.bji, 1e-6);
    }
    for (std::size_t i = 0; i < p.size(); ++i) {
      d[2 * i] = y[2 * i + 1] / p[i].tau;
      d[2 * i + 1] = tau_vdot(p[i], y[2 * i], y[2 * i + 1], g[i]) / p[i].tau;
    }
    return d;
  }
  // classical fourth-order Runge-Kutta with a small fixed step
  void rk4(std::vector<double>& y, double h, int steps) const {
    auto add = [](const std::vector<double>& a, const std::vector<double>& b, double s) {
      std::vector<double> r(a.size());
      for (std::size_t k = 0; k < a.size(); ++k) r[k] = a[k] + s * b[k];
      return r;
    };
    for (int n = 0; n < steps; ++n) {
      const auto k1 = deriv(y);
      const auto k2 = deriv(add(y, k1, h / 2));
      const auto k3 = deriv(add(y, k2, h / 2));
      const auto k4 = deriv(add(y, k3, h));
      for (std::size_t k = 0; k < y.size(); ++k) y[k] += h / 6 * (k1[k] + 2 * k2[k] + 2 * k3[k] + k4[k]);
    }
  }
};

// two oscillators, one adaptive link from angles th0, th1
Network pair(double th0, double th1, double phi, LinkType type, const AdaptParams& ap = {}) {
  Network n;
  n.add_oscillator(kLeg, kLeg.amplitude() * std::sin(th0), kLeg.amplitude() * std::cos(th0));
  n.add_oscillator(kLeg, kLeg.amplitude() * std::sin(th1), kLeg.amplitude() * std::cos(th1));
  n.add_adaptive_link(0, 1, phi, type, ap);
  return n;
}

}  // namespace

TEST(Network, Rkf45MatchesASmallStepRk4Reference) {
  Reference ref;
  ref.p = {OscillatorParams::from(1, 0.26, 2, 0), OscillatorParams::from(1.2, 0.4, 1, 0.1),
           OscillatorParams::from(0.9, 0.2, 3, -0.05)};
  Network n;
  const std::vector<std::array<double, 2>> start = {{0.1, 0.2}, {-0.3, 0.1}, {0.0, 0.05}};
  std::vector<double> y;
  for (std::size_t i = 0; i < 3; ++i) {
    n.add_oscillator(ref.p[i], start[i][0], start[i][1]);
    y.push_back(start[i][0]);
    y.push_back(start[i][1]);
  }
  n.add_link(0, 1, LinkType::forward, 0.3, -0.2);
  n.add_link(2, 1, LinkType::tied, 0.15, 0.25);
  n.add_link(0, 2, LinkType::recurrent, -0.1, 0.05, 0.2, 0.1);
  ref.links = {{0, 1, 0.3, -0.2, 0, 0}, {2, 1, 0.15, 0.25, -0.15, 0.25}, {0, 2, -0.1, 0.05, 0.2, 0.1}};
  for (int second = 1; second <= 5; ++second) {
    ASSERT_TRUE(n.advance(1.0));
    ref.rk4(y, 1e-4, 10000);
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_NEAR(n.x(i), y[2 * i], 2e-7) << "oscillator " << i << " at " << second << " s";
      EXPECT_NEAR(n.v(i), y[2 * i + 1], 2e-7) << "oscillator " << i << " at " << second << " s";
    }
  }
  // the accessors agree with the reference right-hand side
  const auto d = ref.deriv(y);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(n.acceleration(i), d[2 * i + 1] / ref.p[i].tau, 1e-5);
}

TEST(Network, AdvancesInWholeSteps) {
  Network n;
  n.add_oscillator(kLeg, 0, kLeg.amplitude());
  ASSERT_TRUE(n.advance(0.25));
  EXPECT_EQ(n.steps(), 250u);
  EXPECT_DOUBLE_EQ(n.time(), 0.25);
  // other durations are rounded (tests/cpg/network_faults_test.cpp); negative ones are refused
  EXPECT_NE(message_of([&] { n.advance(-0.0105); }).find("finite duration >= 0"), std::string::npos);
  EXPECT_EQ(n.steps(), 250u);
}

TEST(Network, DivergenceIsFlaggedNotACrash) {
  NetworkSettings s;
  s.max_amplitude = 10;
  Network n(s);
  n.add_oscillator(kLeg, 0, kLeg.amplitude());
  n.add_oscillator(kLeg, 0.1, 0.2);
  // a huge coupling in phase with the driven velocity pumps energy beyond ten amplitudes
  n.add_link(0, 1, LinkType::tied, 0, 1e3);
  bool ok = true;
  for (int k = 0; k < 20000 && ok; ++k) ok = n.step();
  EXPECT_FALSE(ok);
  EXPECT_TRUE(n.diverged());
  const auto steps = n.steps();
  EXPECT_FALSE(n.step());
  EXPECT_EQ(n.steps(), steps);
}

TEST(Network, BadSettingsAndLinksAreRefused) {
  NetworkSettings s;
  s.step = 0;
  EXPECT_NE(message_of([&] { Network{s}; }).find("step"), std::string::npos);
  Network n;
  n.add_oscillator(kLeg, 0, 0.2);
  n.add_oscillator(kLeg, 0.2, 0);
  EXPECT_NE(message_of([&] { n.add_link(0, 0, LinkType::forward, 1, 0); }).find("two different"),
            std::string::npos);
  EXPECT_NE(message_of([&] { n.add_link(0, 5, LinkType::forward, 1, 0); }).find("out of range"),
            std::string::npos);
  AdaptParams ap;
  ap.eta = -1e-3;
  EXPECT_NE(message_of([&] { n.add_adaptive_link(0, 1, 0.5, LinkType::tied, ap); }).find("eta"),
            std::string::npos);
  ap = {};
  ap.momentum = 1;
  EXPECT_NE(message_of([&] { n.add_adaptive_link(0, 1, 0.5, LinkType::tied, ap); }).find("momentum"),
            std::string::npos);
  ap = {};
  ap.epoch = 1.5;  // the period is 1 s
  EXPECT_NE(
      message_of([&] { n.add_adaptive_link(0, 1, 0.5, LinkType::tied, ap); }).find("longer than the period"),
      std::string::npos);
  ap.epoch_updating = false;  // without epochs the epoch length is not used
  EXPECT_NO_THROW(n.add_adaptive_link(0, 1, 0.5, LinkType::tied, ap));
  EXPECT_THROW(parse_link_type("d"), std::invalid_argument);
  EXPECT_EQ(parse_link_type("b"), LinkType::recurrent);
  EXPECT_STREQ(to_string(LinkType::tied), "c");
}

// one sample of Eq 3.8-3.9 with the true derivative, then Eq 3.10 with momentum
TEST(Network, AdaptiveUpdateFollowsEq38WithMomentum) {
  AdaptParams ap;
  ap.epoch_updating = false;
  ap.momentum = 0.7;
  ap.eta = 1e-3;
  Network n = pair(0.3, 1.4, 0.25, LinkType::forward, ap);
  const auto every = static_cast<int>(std::lround(ap.interval / n.settings().step));
  auto sample_dirs = [&] {
    const double a = n.amplitude(1);
    return std::array<double, 2>{(n.x(1) - kLeg.x_ref) / a, n.v(1) / a};
  };
  ASSERT_TRUE(n.advance(every * n.settings().step));
  const LinkState l1 = n.link(0);
  const auto d1 = sample_dirs();
  EXPECT_NEAR(l1.a_ij, 2 * ap.eta * l1.error_i * d1[0], 1e-15);
  EXPECT_NEAR(l1.b_ij, 2 * ap.eta * l1.error_i * d1[1], 1e-15);
  EXPECT_NE(l1.error_i, 0);
  ASSERT_TRUE(n.advance(every * n.settings().step));
  const LinkState l2 = n.link(0);
  const auto d2 = sample_dirs();
  EXPECT_NEAR(l2.a_ij - l1.a_ij, 2 * ap.eta * l2.error_i * d2[0] + ap.momentum * l1.a_ij, 1e-15);
  EXPECT_NEAR(l2.b_ij - l1.b_ij, 2 * ap.eta * l2.error_i * d2[1] + ap.momentum * l1.b_ij, 1e-15);
  EXPECT_EQ(l2.a_ji, 0);  // forward links have no backward weights
  EXPECT_EQ(l2.b_ji, 0);
}

// the error of Eq 3.7 vanishes when oscillator i sits exactly at the target phase on its limit cycle
TEST(Network, ErrorVanishesAtTheTargetPhase) {
  AdaptParams ap;
  ap.epoch_updating = false;
  const double phi = 0.3;
  Network n = pair(0.4 + 2 * kPi * phi, 0.4, phi, LinkType::forward, ap);
  ASSERT_TRUE(n.advance(ap.interval));
  EXPECT_NEAR(n.link(0).error_i, 0, 1e-12);
  EXPECT_NEAR(n.link(0).a_ij, 0, 1e-15);
}

TEST(Network, TiedLinksKeepTheirBackwardWeightsTiedAtAllTimes) {
  for (int variant = 0; variant < 3; ++variant) {
    AdaptParams ap;
    ap.epoch_updating = variant != 1;
    ap.tied_backward_error = variant == 2;
    Network n;
    for (double th : {0.0, 2.0, 4.0})
      n.add_oscillator(kLeg, kLeg.amplitude() * std::sin(th), kLeg.amplitude() * std::cos(th));
    n.add_adaptive_link(0, 1, 0.25, LinkType::tied, ap);
    n.add_adaptive_link(2, 1, 0.5, LinkType::tied, ap);
    double moved = 0;
    for (int k = 0; k < 5000; ++k) {
      ASSERT_TRUE(n.step());
      for (std::size_t l = 0; l < 2; ++l) {
        const LinkState s = n.link(l);
        ASSERT_EQ(s.a_ji, -s.a_ij) << "step " << k;
        ASSERT_EQ(s.b_ji, s.b_ij) << "step " << k;
        moved = std::max(moved, std::fabs(s.a_ij) + std::fabs(s.b_ij));
      }
    }
    EXPECT_GT(moved, 1e-3) << "the weights never adapted";
  }
  // a tied link's backward weights follow set_weights too
  Network n = pair(0, 1, 0.5, LinkType::tied);
  n.set_weights(0, 0.3, -0.2, 9, 9);
  EXPECT_EQ(n.link(0).a_ji, -0.3);
  EXPECT_EQ(n.link(0).b_ji, -0.2);
}

// on the limit cycle the full gradient through the tie averages to zero over a period: E_i pulls the shared
// weights one way and E_j, through a_ji = -a_ij, just as hard the other; learning from E_i alone does not
// cancel
TEST(Network, TiedGradientThroughBothErrorsCancelsOverAPeriod) {
  auto change = [](bool both) {
    AdaptParams ap;
    ap.eta = 1e-9;  // weights stay so small that both oscillators stay on their sines
    ap.momentum = 0;
    ap.epoch_updating = false;
    ap.tied_backward_error = both;
    Network n = pair(0.3, 0.3 - 2 * kPi * 0.2, 0.45, LinkType::tied, ap);  // 0.25 cycles off the target
    EXPECT_TRUE(n.advance(kLeg.period()));
    return std::hypot(n.link(0).a_ij, n.link(0).b_ij);
  };
  const double forward = change(false), both = change(true);
  EXPECT_GT(forward, 1e-8);
  EXPECT_LT(both, 1e-3 * forward);
}

TEST(Network, RecurrentLinksAdaptTheirFourWeightsApart) {
  Network n = pair(0.2, 2.5, 0.25, LinkType::recurrent);
  ASSERT_TRUE(n.advance(2.0));
  const LinkState s = n.link(0);
  EXPECT_NE(s.a_ji, 0);
  EXPECT_NE(s.a_ji, -s.a_ij);
  EXPECT_NE(s.error_j, 0);
}

TEST(Network, EpochUpdatingChangesWeightsOnlyAtEpochEnds) {
  AdaptParams ap;
  ap.epoch = 0.1;
  Network n = pair(0.1, 2.9, 0.75, LinkType::tied, ap);
  const auto epoch_steps = static_cast<std::uint64_t>(std::lround(ap.epoch / n.settings().step));
  LinkState last = n.link(0);
  int changes = 0;
  for (int k = 0; k < 3000; ++k) {
    ASSERT_TRUE(n.step());
    const LinkState now = n.link(0);
    if (now.a_ij != last.a_ij || now.b_ij != last.b_ij) {
      EXPECT_EQ(n.steps() % epoch_steps, 0u) << "weights changed inside an epoch at step " << n.steps();
      ++changes;
    }
    last = now;
  }
  EXPECT_GE(changes, 25);  // 30 epochs; almost every one moves the weights
  // without epochs they change with every error sample
  ap.epoch_updating = false;
  Network m = pair(0.1, 2.9, 0.75, LinkType::tied, ap);
  const auto sample_steps = static_cast<std::uint64_t>(std::lround(ap.interval / m.settings().step));
  last = m.link(0);
  std::uint64_t off_sample = 0, on_sample = 0;
  for (int k = 0; k < 1000; ++k) {
    ASSERT_TRUE(m.step());
    const LinkState now = m.link(0);
    if (now.a_ij != last.a_ij) (m.steps() % sample_steps == 0 ? on_sample : off_sample)++;
    last = now;
  }
  EXPECT_EQ(off_sample, 0u);
  EXPECT_GE(on_sample, 3 * (1000 / sample_steps) / 4);  // almost every sample moves them
}

struct LockCase {
  double phi;  // target phi_01 (cycles)
  LinkType type;
};

class PhaseLock : public ::testing::TestWithParam<LockCase> {};

// two oscillators and one adaptive link reach and hold the target phase difference from several starts
// (measured: at most 16 s for types a and c with the default parameters; the budget is 40 s)
TEST_P(PhaseLock, TwoOscillatorsReachTheTarget) {
  const LockCase& c = GetParam();
  Rng rng(derive_seed(7, static_cast<std::uint64_t>(c.phi * 1000), "test/lock"));
  for (int start = 0; start < 3; ++start) {
    Network n = pair(rng.uniform(0, 2 * kPi), rng.uniform(0, 2 * kPi), c.phi, c.type);
    ASSERT_TRUE(n.advance(40.0));
    double worst = 0;
    for (int k = 0; k < 1000; ++k) {
      ASSERT_TRUE(n.step());
      worst = std::max(worst, std::fabs(wrap_cycles(n.phase_difference(0, 1) - c.phi)));
    }
    EXPECT_LT(worst, 0.02) << "target " << c.phi << " type " << to_string(c.type) << " start " << start;
  }
}

INSTANTIATE_TEST_SUITE_P(Targets, PhaseLock,
                         ::testing::Values(LockCase{0.1, LinkType::tied}, LockCase{0.25, LinkType::tied},
                                           LockCase{0.5, LinkType::tied}, LockCase{0.75, LinkType::tied},
                                           LockCase{0.0, LinkType::tied}, LockCase{0.6, LinkType::tied},
                                           LockCase{0.25, LinkType::forward},
                                           LockCase{0.6, LinkType::forward}));
// type (b) is left out on purpose: alone on a pair it takes 40-60 s and sometimes never settles, as the
// seed's §3.4.2 reports (docs/oscillators.md has the measurements)

TEST(Network, AmplitudeRegulationHoldsTheAmplitudeWhileCouplingPumps) {
  for (double control : {0.0, 1.0}) {
    NetworkSettings s;
    s.amplitude_control = control;
    Network n(s);
    n.add_oscillator(kLeg, 0, kLeg.amplitude());
    n.add_oscillator(kLeg, kLeg.amplitude(), 0);
    // a steady coupling in phase with the driven velocity: a stable lock that pumps energy
    n.add_link(0, 1, LinkType::tied, 0, -0.2);
    ASSERT_TRUE(n.advance(30.0));
    double mean = 0;
    for (int k = 0; k < 1000; ++k) {
      ASSERT_TRUE(n.step());
      mean += n.amplitude(0) / 1000;
    }
    if (control > 0) {
      EXPECT_NEAR(mean, kLeg.amplitude(), 1e-3 * kLeg.amplitude());
      EXPECT_LT(n.energy(0), kLeg.energy);
    } else {
      EXPECT_GT(mean, 1.05 * kLeg.amplitude());  // the seed's oscillator grows
      EXPECT_EQ(n.energy(0), kLeg.energy);
    }
  }
}

TEST(Network, SameInputsGiveTheSameBitsAndHash) {
  auto run = [](double th) {
    Network n = pair(0.3, th, 0.5, LinkType::tied);
    EXPECT_TRUE(n.advance(3.0));
    return n.state_hash();
  };
  EXPECT_EQ(run(2.0), run(2.0));
  EXPECT_NE(run(2.0), run(2.0 + 1e-12));
}
