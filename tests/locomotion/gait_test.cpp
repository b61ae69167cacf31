// Locomotion: genome layouts, decode ranges, and the honesty of the fitness.
#include <gtest/gtest.h>

#include <cmath>

#include "modloco/cpg/oscillator.hpp"
#include "modloco/group.hpp"
#include "locomotion/chain_gaits.hpp"
#include "modloco/locomotion.hpp"
#include "modloco/rng.hpp"

using namespace modloco;
using locomotion_test::chain_group;
using locomotion_test::travelling_wave;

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

// a scenario for looking at the network pre-test: as little physics after it as possible
Scenario pretest_only() {
  Scenario s;
  s.locomotion.settle = 0;
  s.locomotion.transition = 0;
  s.locomotion.eval_time = 0.01;
  return s;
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
  Scenario s = pretest_only();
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

namespace {
// the star of GenomeSizesOfTheSeedsChainAndOfAnyTree: module 0 docked to 1, 2 and 3
std::vector<Dock> star_docks() {
  std::vector<Dock> star;
  for (int b = 1; b < 4; ++b) star.push_back({{0, static_cast<Face>(b - 1)}, {b, Face::long_rear}, 0, {}});
  return star;
}

// random genes for a layout, every tenth genome with junk (clamped or NaN) among them
std::vector<double> random_genes(const Wiring& w, PhaseGenome layout, Rng& rng, int trial) {
  std::vector<double> genes(genome_size(w, Encoding::phase, layout));
  for (double& g : genes) {
    const double u = rng.uniform();
    g = trial % 10 == 0 ? (u < 0.2 ? -5.0 : u < 0.4 ? 7.0 : u < 0.5 ? std::nan("") : u) : u;
  }
  return genes;
}

struct Loops {
  int count = 0;       // independent loops of the adaptive links: links - oscillators + connected parts
  double worst = 0;    // largest distance of a loop's sum of targets from a whole number of cycles
};

// Potentials along a breadth-first tree of the adaptive links, theta_j = theta_i - phi_ij; every other link then
// closes one fundamental loop, whose sum of targets is phi_ij - (theta_i - theta_j). Every loop of the graph is a
// sum of fundamental ones, so when these sums are whole numbers of cycles, every loop's is.
Loops loops_of(std::size_t oscillators, const Gait& g) {
  std::vector<std::vector<std::pair<std::size_t, double>>> adj(oscillators);
  for (std::size_t k = 0; k < g.phase_links.size(); ++k) {
    const auto [i, j] = g.phase_links[k];
    adj[i].emplace_back(j, g.phase_target[k]);
    adj[j].emplace_back(i, -g.phase_target[k]);
  }
  std::vector<double> theta(oscillators, std::nan(""));
  int parts = 0;
  for (std::size_t r = 0; r < oscillators; ++r) {
    if (!std::isnan(theta[r])) continue;
    ++parts;
    theta[r] = 0;
    std::vector<std::size_t> queue{r};
    for (std::size_t q = 0; q < queue.size(); ++q)
      for (const auto& [v, phi] : adj[queue[q]])
        if (std::isnan(theta[v])) {
          theta[v] = theta[queue[q]] - phi;
          queue.push_back(v);
        }
  }
  Loops l;
  l.count = static_cast<int>(g.phase_links.size()) - static_cast<int>(oscillators) + parts;
  for (std::size_t k = 0; k < g.phase_links.size(); ++k) {
    const auto [i, j] = g.phase_links[k];
    const double sum = g.phase_target[k] - (theta[i] - theta[j]);
    l.worst = std::max(l.worst, std::abs(sum - std::round(sum)));
  }
  return l;
}
}  // namespace

TEST(Locomotion, PhaseGenomeLayoutsOfTheSeedsChainAndOfAnyTree) {
  const Wiring chain8 = wire_group(8, chain_docks(8));
  EXPECT_EQ(genome_size(chain8, Encoding::phase, PhaseGenome::seed), 68u);  // 9n - 4, the default
  EXPECT_EQ(genome_size(chain8, Encoding::phase, PhaseGenome::per_oscillator), 48u);  // E, x~, theta each
  EXPECT_EQ(genome_size(chain8, Encoding::phase, PhaseGenome::tree), 47u);  // 4n + 2n - 1 tree links
  const Wiring star = wire_group(4, star_docks());
  EXPECT_EQ(genome_size(star, Encoding::phase, PhaseGenome::per_oscillator), 24u);
  EXPECT_EQ(genome_size(star, Encoding::phase, PhaseGenome::tree), 23u);
  // the layout is the phase encoding's only
  EXPECT_EQ(genome_size(chain8, Encoding::network, PhaseGenome::tree), 176u);
  EXPECT_EQ(genome_size(chain8, Encoding::harmonic, PhaseGenome::per_oscillator), 48u);
  for (PhaseGenome layout : {PhaseGenome::per_oscillator, PhaseGenome::tree}) {
    const auto b = genome_blocks(chain8, Encoding::phase, layout);
    ASSERT_EQ(b.size(), 9u);
    EXPECT_EQ(b.back(), genome_size(chain8, Encoding::phase, layout));
    for (int m = 0; m < 8; ++m) EXPECT_LT(b[m], b[m + 1]);
  }
  // the tree: each module's own pair, and the pitch oscillators across each dock
  const auto tree = spanning_tree(star);
  ASSERT_EQ(tree.size(), 7u);
  for (const auto& [i, j] : tree) EXPECT_TRUE(i / 2 == j / 2 || (i % 2 == 1 && j % 2 == 1)) << i << "-" << j;
  EXPECT_EQ(genome_blocks(star, Encoding::phase, PhaseGenome::tree)[1], 4u + 1 + 3);  // the hub leads 3 docks
  EXPECT_EQ(parse_phase_genome("per_oscillator"), PhaseGenome::per_oscillator);
  EXPECT_THROW(parse_phase_genome("ring"), std::invalid_argument);
}

// Issue 19: targets decoded from any per_oscillator or tree genome close around every loop of the oscillator
// graph (a loop's targets sum to a whole number of cycles, 0 mod 2 pi), on a chain and on a branching tree. The
// seed's genome, the default, does not (docs/locomotion.md, "Why ga-phase scores 0"): that is what this guards.
TEST(Locomotion, ConsistentPhaseGenomesCloseAroundEveryLoop) {
  Rng rng(19);
  LocomotionParams p;
  for (const auto& [n, docks] : {std::pair{4, chain_docks(4)}, std::pair{8, chain_docks(8)},
                                 std::pair{4, star_docks()}}) {
    const Wiring w = wire_group(n, docks);
    const std::size_t osc = w.neighbours.size();
    const int graph_loops = static_cast<int>(w.pairs.size() - osc + 1);
    int seed_open = 0;
    for (int trial = 0; trial < 50; ++trial) {
      p.phase_genome = "per_oscillator";
      const Gait all = decode(w, Encoding::phase, random_genes(w, PhaseGenome::per_oscillator, rng, trial), p, 1.4);
      EXPECT_EQ(all.phase_links, w.pairs);  // every wired pair adapts, as in the seed's
      const Loops a = loops_of(osc, all);
      EXPECT_EQ(a.count, graph_loops);
      EXPECT_LT(a.worst, 1e-12) << n << " modules, trial " << trial;
      for (double phi : all.phase_target) {
        EXPECT_GE(phi, -0.5);
        EXPECT_LT(phi, 0.5);
      }

      p.phase_genome = "tree";
      const Gait tree = decode(w, Encoding::phase, random_genes(w, PhaseGenome::tree, rng, trial), p, 1.4);
      EXPECT_EQ(tree.phase_links, spanning_tree(w));
      const Loops t = loops_of(osc, tree);
      EXPECT_EQ(t.count, 0);  // 2n - 1 links joining all 2n oscillators: no loop for a target to break
      EXPECT_LT(t.worst, 1e-12);  // the tree links themselves, to rounding

      p.phase_genome = "seed";
      const Gait seed = decode(w, Encoding::phase, random_genes(w, PhaseGenome::seed, rng, trial), p, 1.4);
      seed_open += loops_of(osc, seed).worst > 0.01;
    }
    EXPECT_GE(seed_open, 45) << n << " modules: the seed's targets, drawn independently, should rarely close";
  }
}

// the seed's 9n - 4 layout stays as it was: per module E and x~ of both oscillators, then one target per pair the
// module leads, phi = gene - 1/2, on the links of Wiring::pairs
TEST(Locomotion, TheSeedsPhaseLayoutIsUnchanged) {
  const Wiring w = wire_group(4, chain_docks(4));
  LocomotionParams p;  // phase_genome "seed" by default
  Rng rng(7);
  std::vector<double> genes(genome_size(w, Encoding::phase));
  for (double& g : genes) g = rng.uniform();
  const Gait g = decode(w, Encoding::phase, genes, p, 1.4);
  EXPECT_EQ(g.phase_links, w.pairs);
  std::vector<double> want;
  std::size_t k = 0;
  for (int m = 0; m < 4; ++m) {
    k += 4;
    for (const auto& [i, j] : w.pairs)
      if (i / 2 == m) want.push_back(genes[k++] - 0.5);
  }
  EXPECT_EQ(k, genes.size());
  EXPECT_EQ(g.phase_target, want);
}

// what the consistent layouts are for: the adaptive links lock in the pre-test where the seed's targets cannot
TEST(Locomotion, ConsistentPhaseGenomesLockInThePretest) {
  const int n = 4;
  const WorldState g = chain_group(n);
  const Wiring w = wire_group(n, g.docks);
  Scenario s = pretest_only();
  Rng rng(4);
  for (const PhaseGenome layout : {PhaseGenome::per_oscillator, PhaseGenome::tree}) {
    s.locomotion.phase_genome = to_string(layout);
    std::vector<double> genes(genome_size(w, Encoding::phase, layout));
    for (double& x : genes) x = rng.uniform();  // the phases or targets
    // sqrt(E) about 0.15 rad and x~ = 0 (as in PhaseTargetsLock... above), so that locking cannot saturate;
    // per module E, x~ (, theta) of each oscillator first
    const auto blocks = genome_blocks(w, Encoding::phase, layout);
    const std::size_t per_osc = layout == PhaseGenome::per_oscillator ? 3 : 2;
    for (int m = 0; m < n; ++m)
      for (std::size_t o = 0; o < 2; ++o) {
        genes[blocks[m] + o * per_osc] = 0.1;
        genes[blocks[m] + o * per_osc + 1] = 0.5;
      }
    const Evaluation ev = evaluate_genes(s, g, Encoding::phase, genes);
    ASSERT_GE(ev.pretest_phase_error, 0) << to_string(layout) << ": " << ev.reason;
    EXPECT_LT(ev.pretest_phase_error, 0.05) << to_string(layout);
  }
}
