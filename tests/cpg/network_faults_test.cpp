// Regression tests of the oscillator-network faults of issue 19 (docs/oscillators.md, "Faults fixed"), and
// the phase rule beside the seed's algorithm.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "modloco/config.hpp"
#include "modloco/cpg/gaits.hpp"
#include "modloco/cpg/network.hpp"
#include "modloco/rng.hpp"

using namespace modloco;
using namespace modloco::cpg;

namespace {

const OscillatorParams kLeg = OscillatorParams::from(1, 15 * kPi / 180, 2, 0);

// the quadruped's loop of four with tied adaptive links toward the walk, from fixed angles
Network walk_loop(double control, const AdaptParams& ap = {}) {
  NetworkSettings ns;
  ns.amplitude_control = control;
  Network n(ns);
  for (double t : {0.3, 2.0, 4.1, 5.5})
    n.add_oscillator(kLeg, kLeg.amplitude() * std::sin(t), kLeg.amplitude() * std::cos(t));
  const std::size_t links[4][2] = {{0, 1}, {3, 2}, {0, 3}, {1, 2}};
  const double targets[4] = {0.75, 0.75, 0.5, 0.5};
  for (int k = 0; k < 4; ++k) n.add_adaptive_link(links[k][0], links[k][1], targets[k], LinkType::tied, ap);
  return n;
}

// a ring of n oscillators, link k from k+1 to k with target phi, at the given angles
Network ring(const std::vector<double>& angles, double phi, double control, const AdaptParams& ap = {}) {
  NetworkSettings ns;
  ns.amplitude_control = control;
  Network n(ns);
  for (double t : angles)
    n.add_oscillator(kLeg, kLeg.amplitude() * std::sin(t), kLeg.amplitude() * std::cos(t));
  for (std::size_t k = 0; k < angles.size(); ++k)
    n.add_adaptive_link(k, (k + 1) % angles.size(), phi, LinkType::tied, ap);
  return n;
}

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

}  // namespace

// GSL's evolve starts a step from the derivative saved at the end of the previous one. After the weights
// (adaptation, set_weights) or the energies (regulation) change, that derivative is stale. The reference
// resets the driver after every step (set_state to the same values), so it always starts from the current
// right-hand side; the network must follow it to the bit. Before the fix the two parted by 1e-7 to 1e-6 of
// the amplitude.
TEST(NetworkFaults, EveryStepStartsFromTheCurrentRightHandSide) {
  for (double control : {0.0, 1.0}) {
    Network n = walk_loop(control), ref = walk_loop(control);
    for (int k = 0; k < 5000; ++k) {
      ASSERT_TRUE(n.step());
      ASSERT_TRUE(ref.step());
      ref.set_state(0, ref.x(0), ref.v(0));
    }
    for (std::size_t i = 0; i < n.size(); ++i) {
      EXPECT_TRUE(same_bits(n.x(i), ref.x(i)))
          << "control " << control << " x" << i << ": " << n.x(i) - ref.x(i);
      EXPECT_TRUE(same_bits(n.v(i), ref.v(i)))
          << "control " << control << " v" << i << ": " << n.v(i) - ref.v(i);
    }
  }
  // plain weights changed by hand every 0.1 s
  auto plain = [] {
    Network n;
    n.add_oscillator(kLeg, 0, kLeg.amplitude());
    n.add_oscillator(kLeg, kLeg.amplitude(), 0);
    n.add_link(0, 1, LinkType::tied, 0.05, -0.1);
    return n;
  };
  Network n = plain(), ref = plain();
  for (int k = 0; k < 3000; ++k) {
    if (k % 100 == 0) {
      const double w = 0.1 * std::sin(0.01 * k);
      n.set_weights(0, w, -0.1);
      ref.set_weights(0, w, -0.1);
    }
    ASSERT_TRUE(n.step());
    ASSERT_TRUE(ref.step());
    ref.set_state(1, ref.x(1), ref.v(1));
  }
  EXPECT_TRUE(same_bits(n.x(0), ref.x(0))) << n.x(0) - ref.x(0);
  EXPECT_TRUE(same_bits(n.v(0), ref.v(0))) << n.v(0) - ref.v(0);
}

// the momentum memory determines the next weight changes: two networks alike in time, states, energies,
// weights and targets but not in that memory must not hash alike
TEST(NetworkFaults, StateHashCoversTheMomentumMemory) {
  Network learnt = walk_loop(0), frozen = walk_loop(0);
  frozen.set_learning(false);
  ASSERT_TRUE(learnt.advance(0.55));
  ASSERT_TRUE(frozen.advance(0.55));
  frozen.set_learning(true);
  for (std::size_t i = 0; i < learnt.size(); ++i) {
    learnt.set_state(i, learnt.x(i), learnt.v(i));  // both drivers reset alike
    frozen.set_state(i, learnt.x(i), learnt.v(i));
  }
  for (std::size_t k = 0; k < learnt.link_count(); ++k) {
    const LinkState l = learnt.link(k);
    frozen.set_weights(k, l.a_ij, l.b_ij, l.a_ji, l.b_ji);
  }
  EXPECT_NE(learnt.state_hash(), frozen.state_hash());
  // and the futures do differ, so equal hashes would have been a false promise
  ASSERT_TRUE(learnt.advance(1.0));
  ASSERT_TRUE(frozen.advance(1.0));
  EXPECT_NE(learnt.link(0).a_ij, frozen.link(0).a_ij);
}

TEST(NetworkFaults, StateHashCoversTheRemainderOfAdvance) {
  Network a = walk_loop(0), b = walk_loop(0);
  ASSERT_TRUE(a.advance(0.0104));  // 10 steps, 0.4 ms carried
  ASSERT_TRUE(b.advance(0.0100));  // 10 steps, nothing carried
  EXPECT_NE(a.state_hash(), b.state_hash());
}

// any duration is accepted: the total asked of advance() is rounded to whole steps, halves up, and what is
// left carries over to the next call
TEST(NetworkFaults, AdvanceAcceptsAnyDurationAndCarriesTheRemainder) {
  Network n;
  n.add_oscillator(kLeg, 0, kLeg.amplitude());
  ASSERT_TRUE(n.advance(0.0105));
  EXPECT_EQ(n.steps(), 11u);  // 10.5 steps round up
  ASSERT_TRUE(n.advance(0.0105));
  EXPECT_EQ(n.steps(), 21u);  // 21 steps asked in all
  for (int k = 0; k < 1000; ++k) ASSERT_TRUE(n.advance(1.0 / 3));
  EXPECT_EQ(n.steps(), 21u + 333333u);  // 333.33 s in thirds, no drift
  ASSERT_TRUE(n.advance(0));
  EXPECT_EQ(n.steps(), 21u + 333333u);
  EXPECT_THROW(n.advance(-0.1), std::invalid_argument);
  EXPECT_THROW(n.advance(std::nan("")), std::invalid_argument);
}

// each link knows its target, so any network can report its phase errors
TEST(NetworkFaults, PhaseErrorOfAnyNetwork) {
  Network n = ring({0.0, 1.0, 2.5}, 0.25, 0);
  n.add_link(0, 2, LinkType::forward, 0.1, 0.1);  // plain links have no target and no error
  double worst = 0;
  for (std::size_t k = 0; k < 3; ++k) {
    const LinkState l = n.link(k);
    const double expect = std::fabs(wrap_cycles(n.phase_difference(l.i, l.j) - 0.25));
    EXPECT_DOUBLE_EQ(n.phase_error(k), expect);
    worst = std::max(worst, expect);
  }
  EXPECT_EQ(n.phase_error(3), 0);
  EXPECT_DOUBLE_EQ(n.worst_phase_error(), worst);
  ConvergenceWatch w(0.05, 0.5);
  EXPECT_FALSE(w.update(0.0, 0.01));
  EXPECT_FALSE(w.update(0.4, 0.01));
  EXPECT_TRUE(w.update(0.5, 0.01));
  EXPECT_FALSE(w.update(0.6, 0.05));  // the window breaks
  EXPECT_EQ(w.since(), -1);
}

// an inconsistent ring (1/4 cycle per link, 3/4 around the loop) cannot lock: the seed's weights grow without
// end (measured 20 at 40 s). A bound holds them and the link counts the changes it clipped.
TEST(NetworkFaults, RunawayWeightsAreBoundedAndReported) {
  const std::vector<double> angles = {0.1, 2.0, 4.0};
  Network free = ring(angles, 0.25, 0);
  ASSERT_TRUE(free.advance(40.0));
  EXPECT_GT(free.largest_weight(), 5.0);
  AdaptParams ap;
  ap.max_weight = 2;
  Network bounded = ring(angles, 0.25, 0, ap);
  ASSERT_TRUE(bounded.advance(40.0));
  EXPECT_LE(bounded.largest_weight(), 2.0);
  std::uint64_t clamped = 0;
  for (std::size_t k = 0; k < 3; ++k) clamped += bounded.link(k).clamped;
  EXPECT_GT(clamped, 0u);
  // a consistent ring never reaches the bound
  Network fine = ring(angles, 1.0 / 3, 0, ap);
  ASSERT_TRUE(fine.advance(40.0));
  for (std::size_t k = 0; k < 3; ++k) EXPECT_EQ(fine.link(k).clamped, 0u);
  EXPECT_LT(fine.worst_phase_error(), 0.05);
}

TEST(NetworkFaults, NewParametersAreRefusedWhenBad) {
  for (auto bad : {+[](AdaptParams& p) { p.max_weight = -1; }, +[](AdaptParams& p) { p.coupling = -1; },
                   +[](AdaptParams& p) { p.lock_width = 0; }, +[](AdaptParams& p) { p.lock_width = 0.5; }}) {
    AdaptParams p;
    bad(p);
    EXPECT_THROW(validate(p), std::invalid_argument);
  }
  EXPECT_EQ(parse_adapt_rule("phase"), AdaptRule::phase);
  EXPECT_EQ(parse_adapt_rule("seed"), AdaptRule::seed);
  EXPECT_THROW(parse_adapt_rule("fast"), std::invalid_argument);
}

// the phase rule: weights of fixed size, pointing so that the cycle-averaged pull closes the phase error
TEST(PhaseRule, LocksPairsAtEveryTargetWithBoundedWeights) {
  AdaptParams ap;
  ap.rule = AdaptRule::phase;
  Rng rng(derive_seed(3, 0, "test/phase-rule"));
  for (double phi : {0.0, 0.1, 0.25, 0.5, 0.6, 0.75, 0.9})
    for (LinkType type : {LinkType::forward, LinkType::tied})
      for (int start = 0; start < 3; ++start) {
        NetworkSettings ns;
        ns.amplitude_control = 1;
        Network n(ns);
        for (int i = 0; i < 2; ++i) {
          const double t = rng.uniform(0, 2 * kPi);
          n.add_oscillator(kLeg, kLeg.amplitude() * std::sin(t), kLeg.amplitude() * std::cos(t));
        }
        n.add_adaptive_link(0, 1, phi, type, ap);
        double wmax = 0;
        for (int k = 0; k < 10000; ++k) {
          ASSERT_TRUE(n.step());
          wmax = std::max(wmax, std::hypot(n.link(0).a_ij, n.link(0).b_ij));
        }
        EXPECT_LT(n.worst_phase_error(), 0.01) << "target " << phi << " type " << to_string(type);
        EXPECT_LE(wmax, kLeg.amplitude() * (1 + 1e-12));  // coupling 1, one link per oscillator
      }
}

// a ring of three with consistent targets under the amplitude regulation. The seed's rule can sit in a
// twisted state (every link 1/3 cycle off) where its weights grow; the regulation then drove the energies to
// E/100 and the run diverged (start 5 below, at 32 s, before the fix). It must not diverge now; the phase
// rule locks every start with the amplitude held.
TEST(PhaseRule, RingOfThreeWithRegulationLocksFromRandomStarts) {
  Rng rng(derive_seed(5, 0, "test/ring3"));
  for (AdaptRule rule : {AdaptRule::seed, AdaptRule::phase}) {
    AdaptParams ap;
    ap.rule = rule;
    for (int start = 0; start < 10; ++start) {
      std::vector<double> angles(3);
      for (double& t : angles) t = rng.uniform(0, 2 * kPi);
      Network n = ring(angles, 1.0 / 3, 1, ap);
      ASSERT_TRUE(n.advance(60.0)) << to_string(rule) << " start " << start << " diverged";
      if (rule == AdaptRule::seed) continue;
      EXPECT_LT(n.worst_phase_error(), 0.01) << "start " << start;
      EXPECT_LE(n.largest_weight(), kLeg.amplitude() / 2 * (1 + 1e-12)) << "start " << start;
      for (std::size_t i = 0; i < 3; ++i)
        EXPECT_NEAR(n.amplitude(i), kLeg.amplitude(), 0.02 * kLeg.amplitude());
    }
  }
}

// The phase rule's changes (issue 19, last goals) must leave the seed's algorithm bit for bit as it was: its
// state hash after 5 s on the quadruped's loop, without and with the regulation, and on a ring of three with
// the regulation, pinned to the values the base commit (cceee91) gave.
TEST(PhaseRule, TheSeedRulesTrajectoryIsUnchanged) {
  const std::uint64_t pinned[3] = {0xc5bbd0aa3cdff07bULL, 0x5e25804e7071b268ULL, 0xe5d5628a968cbf2dULL};
  std::uint64_t got[3];
  Network loop0 = walk_loop(0), loop1 = walk_loop(1);
  Network ring3 = ring({0.4, 2.5, 4.4}, 1.0 / 3, 1);
  ASSERT_TRUE(loop0.advance(5.0));
  ASSERT_TRUE(loop1.advance(5.0));
  ASSERT_TRUE(ring3.advance(5.0));
  got[0] = loop0.state_hash();
  got[1] = loop1.state_hash();
  got[2] = ring3.state_hash();
  for (int k = 0; k < 3; ++k) EXPECT_EQ(got[k], pinned[k]) << "network " << k << ": 0x" << std::hex << got[k];
}

// The phase rule's lock width is AdaptParams::lock_width (1/8 cycle) but at most 1/(2 L) on a loop whose
// shortest length is L, so that a loop's twisted states (errors near 1/L on every link) stay unstable
// however long the loop is, while short loops such as the quadruped's get a soft lock.
TEST(PhaseRule, LockWidthFollowsTheShortestLoopThroughEachLink) {
  AdaptParams ap;
  ap.rule = AdaptRule::phase;
  auto angles = [](std::size_t n) {
    std::vector<double> a(n);
    for (std::size_t k = 0; k < n; ++k) a[k] = 0.7 * static_cast<double>(k);
    return a;
  };
  Network loop = walk_loop(1, ap);
  for (std::size_t k = 0; k < 4; ++k) EXPECT_DOUBLE_EQ(loop.link(k).lock_width, 0.125);
  Network ring16 = ring(angles(16), 1.0 / 16, 1, ap);
  for (std::size_t k = 0; k < 16; ++k) EXPECT_DOUBLE_EQ(ring16.link(k).lock_width, 1.0 / 32);
  // a ring of seven (1/14), then a chord 0-3 splits it into loops of four (0-1-2-3) and five (0-3-4-5-6)
  Network g = ring(angles(7), 0, 1, ap);
  EXPECT_DOUBLE_EQ(g.link(0).lock_width, 0.5 / 7);
  const std::size_t chord = g.add_adaptive_link(0, 3, 0, LinkType::tied, ap);
  EXPECT_DOUBLE_EQ(g.link(chord).lock_width, 0.125);  // on the loop 0-1-2-3 of four
  EXPECT_DOUBLE_EQ(g.link(1).lock_width, 0.125);      // 1-2, on the same loop
  EXPECT_DOUBLE_EQ(g.link(4).lock_width, 0.1);        // 4-5, shortest loop 0-3-4-5-6 of five
  Network pair(NetworkSettings{});
  pair.add_oscillator(kLeg, 0, kLeg.amplitude());
  pair.add_oscillator(kLeg, kLeg.amplitude(), 0);
  pair.add_adaptive_link(0, 1, 0.25, LinkType::tied, ap);
  EXPECT_DOUBLE_EQ(pair.link(0).lock_width, 0.125);
  // the seed's rule has none
  EXPECT_EQ(walk_loop(1).link(0).lock_width, 0);
}

// The regulation of a network with phase-rule links takes the power the links feed in off the energy at
// once (feed-forward). Before, only the integral part (1/s) acted, so an oscillator that had just locked ran
// about 0.7 deg above its 15 deg, and 1 s into the held window after bound -> walk up to 2.6 deg off. The
// quadruped's six transitions must now each take at most half the seed's Table 3.1(b) and end within 1 deg
// of 15 deg. 8 trials each, on gaits.seed 3 (neither the streams the parameters were chosen on, 2, nor
// those reported in docs/oscillators.md, 1).
TEST(PhaseRule, QuadrupedTransitionsAreFastAndKeepTheAmplitude) {
  Scenario s;
  s.gaits.seed = 3;
  Algorithm alg;
  alg.rule = AdaptRule::phase;
  alg.amplitude_control = 1;
  for (int from = 0; from < kGaitCount; ++from)
    for (int to = 0; to < kGaitCount; ++to) {
      if (from == to) continue;
      std::vector<TrialResult> trials;
      for (int t = 0; t < 8; ++t) {
        trials.push_back(run_transition_trial(s, from, to, t, alg));
        const TrialResult& r = trials.back();
        ASSERT_TRUE(r.converged) << gait_name(from) << " -> " << gait_name(to) << " trial " << t;
        EXPECT_LT(std::fabs(r.amplitude_deg_end - 15), 1.0)
            << gait_name(from) << " -> " << gait_name(to) << " trial " << t;
      }
      const double goal = seed_table()[static_cast<std::size_t>(from)][static_cast<std::size_t>(to)] / 2;
      EXPECT_LE(summarise(trials, from, to).mean_s, goal) << gait_name(from) << " -> " << gait_name(to);
    }
  for (int gait = 0; gait < kGaitCount; ++gait) {
    s.gaits.drift_time = 2;
    const DriftResult d = run_drift(s, gait, alg);
    EXPECT_NEAR(d.amplitude_deg_start, 15, 0.3) << gait_name(gait);
  }
}
