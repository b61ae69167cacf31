// Locomotion: genome layouts, decode ranges, and the honesty of the fitness.
#include <gtest/gtest.h>

#include <cmath>

#include "modloco/cpg/oscillator.hpp"
#include "modloco/group.hpp"
#include "modloco/locomotion.hpp"
#include "modloco/rng.hpp"

using namespace modloco;

namespace {
// docks of a chain 0-1-2-...-(n-1)
std::vector<Dock> chain_docks(int n) {
  std::vector<Dock> d;
  for (int i = 0; i + 1 < n; ++i) {
    Dock k;
    k.a = {i, Face::short_front};
    k.b = {i + 1, Face::long_rear};
    d.push_back(k);
  }
  return d;
}

// a straight chain of legless modules built by hand, stood on the ground
WorldState chain_group(int n) {
  Scenario s;
  s.world.solver = "step";
  World w(s);
  for (int i = 0; i < n; ++i) w.add_module(0.07 * i, 0, 0, false, Mode::external);
  for (int i = 0; i + 1 < n; ++i) w.attach(i, Face::short_front, i + 1, Face::long_rear);
  w.advance_to(0.2);
  w.canonicalise();
  return stand_group(s.module, w.state());
}

// a harmonic gait: every pitch joint swings with amplitude a (rad) at phase lag `lag` (rad) per module, yaw still
std::vector<double> travelling_wave(int n, double a, double lag, double limit) {
  // genes per oscillator: A/(limit - |x~|), phi/(2 pi), (x~ + pi/4)/(pi/2)
  std::vector<double> g;
  for (int m = 0; m < n; ++m)
    for (int axis = 0; axis < 2; ++axis) {
      const double amp = axis == 1 ? a : 0;
      g.push_back(amp / limit);
      g.push_back(std::fmod(m * lag / (2 * kPi) + 10, 1.0));
      g.push_back(0.5);  // x~ = 0
    }
  return g;
}
}  // namespace

TEST(Locomotion, GenomeSizesOfTheSeedsChainAndOfAnyTree) {
  const Wiring chain8 = wire_group(8, chain_docks(8));
  EXPECT_EQ(genome_size(chain8, Encoding::network), 176u);  // seed §4.1.1
  EXPECT_EQ(genome_size(chain8, Encoding::phase), 68u);     // seed §4.1.2
  EXPECT_EQ(genome_size(chain8, Encoding::harmonic), 48u);  // 3 per oscillator
  // a star: module 0 docked to 1, 2, 3; the formulas 8n + 16(n-1), 9n - 4, 6n hold for every tree
  std::vector<Dock> star;
  for (int b = 1; b < 4; ++b) star.push_back({{0, static_cast<Face>(b - 1)}, {b, Face::long_rear}, 0, {}});
  const Wiring w = wire_group(4, star);
  EXPECT_EQ(genome_size(w, Encoding::network), 8u * 4 + 16u * 3);
  EXPECT_EQ(genome_size(w, Encoding::phase), 9u * 4 - 4);
  EXPECT_EQ(genome_size(w, Encoding::harmonic), 24u);
  EXPECT_EQ(w.neighbours[0].size(), 1u + 2 * 3);  // its partner and both oscillators of three neighbours
  EXPECT_EQ(w.neighbours[2].size(), 1u + 2);
  // blocks: module m's genes are contiguous and cover the genome
  for (Encoding e : {Encoding::network, Encoding::phase, Encoding::harmonic}) {
    const auto b = genome_blocks(chain8, e);
    ASSERT_EQ(b.size(), 9u);
    EXPECT_EQ(b.front(), 0u);
    EXPECT_EQ(b.back(), genome_size(chain8, e));
    for (int m = 0; m < 8; ++m) EXPECT_LT(b[m], b[m + 1]);
  }
  EXPECT_EQ(genome_blocks(chain8, Encoding::network)[1], 4u + 2 * (3 + 3));  // an end module: 2 x (2 + 2 x 3)
}

TEST(Locomotion, DecodeRangesHoldForAnyGenome) {
  const Wiring w = wire_group(8, chain_docks(8));
  LocomotionParams p;
  const double limit = kPi / 2;
  Rng rng(3);
  for (Encoding e : {Encoding::network, Encoding::phase, Encoding::harmonic}) {
    for (int trial = 0; trial < 200; ++trial) {
      std::vector<double> genes(genome_size(w, e));
      for (double& g : genes) {
        const double u = rng.uniform();
        g = trial % 10 == 0 ? (u < 0.3 ? -5.0 : u < 0.6 ? 7.0 : std::nan("")) : u;  // also junk
      }
      const Gait gait = decode(w, e, genes, p, limit);
      for (const OscGene& o : gait.osc) {
        EXPECT_LE(std::abs(o.x_ref), kPi / 4 + 1e-12);
        if (e == Encoding::harmonic) {
          EXPECT_GE(o.amplitude, 0);
          EXPECT_LE(o.amplitude + std::abs(o.x_ref), limit + 1e-12);
          EXPECT_GE(o.phase, 0);
          EXPECT_LE(o.phase, 2 * kPi);
        } else {
          EXPECT_GT(o.energy, 0);  // |x~| < sqrt(E) + |x~|
          EXPECT_LE(std::sqrt(o.energy) + std::abs(o.x_ref), limit + 1e-12);
        }
      }
      for (const auto& c : gait.coupling)
        for (const auto& [a, b] : c) {
          EXPECT_LE(std::abs(a), 2.0);
          EXPECT_LE(std::abs(b), 2.0);
        }
      for (double phi : gait.phase_target) {
        EXPECT_GE(phi, -0.5);
        EXPECT_LT(phi, 0.5 + 1e-12);
      }
    }
  }
  EXPECT_THROW(decode(w, Encoding::harmonic, std::vector<double>(3), p, limit), std::invalid_argument);
}

TEST(Locomotion, AnExplodingRunScoresZeroAndSaysSo) {
  Scenario s;
  s.locomotion.eval_time = 2;
  s.world.explode_speed = 1e-3;  // an injected fault: any motion at all counts as an explosion
  const WorldState g = chain_group(4);
  const Evaluation ev = evaluate_genes(s, g, Encoding::harmonic, travelling_wave(4, 0.6, 1.0, kPi / 2 - 0.2));
  EXPECT_TRUE(ev.rejected);
  EXPECT_EQ(ev.fitness, 0);
  EXPECT_EQ(ev.reason.rfind("exploded", 0), 0u) << ev.reason;
}

TEST(Locomotion, AJumpingExploitIsRejectedAndASlowHonestGaitIsNot) {
  const WorldState g = chain_group(4);
  Scenario s;
  s.locomotion.eval_time = 5;
  const double limit = s.module.joint_limit - s.locomotion.angle_margin;
  // honest: a gentle travelling wave of the pitch joints at 1 Hz
  const Evaluation honest = evaluate_genes(s, g, Encoding::harmonic, travelling_wave(4, 0.35, 1.2, limit));
  EXPECT_FALSE(honest.rejected) << honest.reason;
  EXPECT_GT(honest.distance, 0.005);
  RecordProperty("honest_distance", std::to_string(honest.distance));
  // the exploit: every pitch joint slammed through its whole range in phase, 6 times a second
  Scenario fast = s;
  fast.locomotion.frequency = 6;
  const auto slam = travelling_wave(4, limit, 0.0, limit);
  const Evaluation exploit = evaluate_genes(fast, g, Encoding::harmonic, slam);
  EXPECT_TRUE(exploit.rejected) << "distance " << exploit.distance << " rise " << exploit.max_rise << " vz "
                                << exploit.max_vertical_speed;
  EXPECT_EQ(exploit.fitness, 0);
  RecordProperty("exploit_reason", exploit.reason);
  // the seed's fitness would have taken it
  fast.locomotion.allow_artifacts = true;
  const Evaluation seed_way = evaluate_genes(fast, g, Encoding::harmonic, slam);
  if (seed_way.reason.rfind("exploded", 0) != 0) {
    EXPECT_FALSE(seed_way.rejected) << seed_way.reason;
    EXPECT_EQ(seed_way.fitness, seed_way.distance);
  }
}

TEST(Locomotion, EvaluationIsDeterministic) {
  const WorldState g = chain_group(3);
  Scenario s;
  s.locomotion.eval_time = 2;
  Rng rng(5);
  for (Encoding e : {Encoding::harmonic, Encoding::network, Encoding::phase}) {
    std::vector<double> genes(genome_size(wire_group(3, g.docks), e));
    for (double& x : genes) x = rng.uniform();
    const Evaluation a = evaluate_genes(s, g, e, genes), b = evaluate_genes(s, g, e, genes);
    EXPECT_EQ(a.distance, b.distance) << to_string(e);
    EXPECT_EQ(a.reason, b.reason) << to_string(e);
    EXPECT_EQ(a.sim_seconds, b.sim_seconds) << to_string(e);
    EXPECT_GT(a.sim_seconds, 0) << to_string(e);
  }
}

// The seed's phase encoding (§4.1.2) asks every adaptive link for its own phase difference. On a chain the
// oscillators form loops (a module's two oscillators with each of a neighbour's), so targets drawn independently
// ask for loop sums that cannot all hold, and the network never locks (docs/locomotion.md, "ga-phase").
TEST(Locomotion, PhaseTargetsLockWhenEveryLoopAddsUpAndNotWhenOneCannot) {
  const int n = 4;
  const WorldState g = chain_group(n);
  const Wiring w = wire_group(n, g.docks);
  Scenario s;  // the pre-test is what is looked at: as little physics after it as possible
  s.locomotion.settle = 0;
  s.locomotion.transition = 0;
  s.locomotion.eval_time = 0.01;
  // targets phi_ij = theta_i - theta_j for one phase theta per oscillator: every loop sums to zero
  auto genome = [&](bool frustrate) {
    std::vector<double> genes;
    for (int m = 0; m < n; ++m) {
      for (int o = 0; o < 2; ++o) genes.insert(genes.end(), {0.1, 0.5});  // sqrt(E) about 0.15 rad, x~ = 0
      for (const auto& [i, j] : w.pairs) {
        if (i / 2 != m) continue;
        double phi = cpg::wrap_cycles(0.13 * i - 0.13 * j);
        // module 1's own pair half a cycle off: the loops through it and module 0 no longer add up
        if (frustrate && i == 2 && j == 3) phi = cpg::wrap_cycles(phi + 0.5);
        genes.push_back(phi + 0.5);
      }
    }
    return genes;
  };
  const Evaluation locked = evaluate_genes(s, g, Encoding::phase, genome(false));
  ASSERT_GE(locked.pretest_phase_error, 0) << locked.reason;
  EXPECT_LT(locked.pretest_phase_error, 0.05);
  EXPECT_GE(locked.pretest_growth, 1);  // locking pumps energy in (docs/oscillators.md section 4)
  EXPECT_LT(locked.pretest_peak, s.module.joint_limit + s.locomotion.saturation_margin);
  const Evaluation frustrated = evaluate_genes(s, g, Encoding::phase, genome(true));
  EXPECT_GT(frustrated.pretest_phase_error, 0.1);
}
