#pragma once
/// Locomotion of an assembled group (seed ch. 4): every module's two joints driven by two oscillators wired from
/// the dock graph, the three genome encodings of the seed, and the evaluation of a gait with honesty checks.
///
/// Oscillator k = 2 m + axis drives joint `axis` of module m (axis 0 yaw, 1 pitch). Wiring (seed §4.1.1): the
/// two oscillators of a module are coupled, and each oscillator is coupled to both oscillators of every docked
/// neighbour. Genes are normalised to [0, 1] and laid out module by module, so that module m owns one contiguous
/// block (the local random search of §4.2 lets each module draw its own).
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

#include "modloco/params.hpp"
#include "modloco/world.hpp"

namespace modloco {

/// how a genome is read (seed §4.1.1, §4.1.2, §4.2)
enum class Encoding {
  network,   ///< (a) {E_i, x~_i, C_i} per oscillator, C_i the couplings (a_ij, b_ij) from every wired j: Eq 3.5
  phase,     ///< (b) {E_i, x~_i} per oscillator and the target phase differences, couplings learned online
  harmonic,  ///< (c) {A_i, phi_i, x~_i} per oscillator: Eq 4.1
};
const char* to_string(Encoding e);
/// "network" / "a", "phase" / "b", "harmonic" / "c"; throws std::invalid_argument otherwise
Encoding parse_encoding(const std::string& s);

/// the oscillator wiring of a group
struct Wiring {
  int modules = 0;
  /// for each oscillator, the oscillators it is coupled to (ascending)
  std::vector<std::vector<int>> neighbours;
  /// the undirected couplings (i < j), intra-module ones first per module, in gene order
  std::vector<std::pair<int, int>> pairs;
};
Wiring wire_group(int modules, const std::vector<Dock>& docks);

// PhaseGenome (locomotion.phase_genome), its parse_phase_genome and to_string: modloco/params.hpp

/// the spanning tree of the oscillators that PhaseGenome::tree adapts, as entries of Wiring::pairs in their
/// order: every module's own pair, and for each dock the link between the two pitch oscillators (2a + 1,
/// 2b + 1) unless it would close a loop (a group whose docks form a cycle)
std::vector<std::pair<int, int>> spanning_tree(const Wiring& w);

/// genes of a genome for this wiring: network 8n + 8 sum(deg) (176 for the seed's 8-chain), harmonic 6n;
/// phase with the seed's layout n + 4 (docks) + 4n (68), per_oscillator 6n (48), tree 4n + 2n - 1 (47)
std::size_t genome_size(const Wiring& w, Encoding e, PhaseGenome layout = PhaseGenome::seed);

/// where each module's genes start: module m owns [blocks[m], blocks[m + 1]); blocks.back() == genome_size
std::vector<std::size_t> genome_blocks(const Wiring& w, Encoding e, PhaseGenome layout = PhaseGenome::seed);

/// one decoded oscillator
struct OscGene {
  double energy = 0;     ///< E (rad^2); sqrt(E) + |x~| <= joint limit
  double x_ref = 0;      ///< x~ (rad), in [-pi/4, pi/4]
  double amplitude = 0;  ///< harmonic A (rad), A + |x~| <= joint limit
  double phase = 0;      ///< harmonic phi (rad), in [0, 2 pi)
};
/// a decoded genome
struct Gait {
  Encoding encoding = Encoding::harmonic;
  double frequency = 1;                  ///< Hz, the same for all oscillators (seed: 1 Hz)
  std::vector<OscGene> osc;              ///< one per oscillator
  /// network: (a_ij, b_ij) for each i and each j in neighbours[i], in that order (flattened per oscillator)
  std::vector<std::vector<std::pair<double, double>>> coupling;
  /// phase: the oscillator pairs (i, j) joined by adaptive links: Wiring::pairs, or spanning_tree() for the
  /// tree layout
  std::vector<std::pair<int, int>> phase_links;
  /// phase: target phi_ij = (theta_i - theta_j) / 2 pi (cycles, in [-1/2, 1/2)) for each entry of phase_links
  std::vector<double> phase_target;
};

/// decode normalised genes (each clamped into [0, 1]) with the seed's ranges: x~ in [-pi/4, pi/4],
/// a, b in [-2, 2], 0 < sqrt(E) <= limit - |x~|, phases theta in [0, 1) cycles; the phase encoding's layout is
/// p.phase_genome. Throws std::invalid_argument on a wrong length or an unknown layout
Gait decode(const Wiring& w, Encoding e, const std::vector<double>& genes, const LocomotionParams& p,
            double joint_limit);

/// what an evaluation found
struct Evaluation {
  double distance = 0;     ///< horizontal distance covered by the centre of mass over the evaluation (m)
  double fitness = 0;      ///< distance, or 0 when rejected
  bool rejected = false;
  std::string reason;      ///< which check fired, then what it measured: "exploded: ...", "diverged", "saturated: ...", "airborne: ...", ...
  double sim_seconds = 0;  ///< simulated time this evaluation cost, re-evaluations included (s)
  // what the checks measured (for the report)
  double max_rise = 0;          ///< highest rise of the centre of mass above its settled height (m)
  double max_vertical_speed = 0;///< fastest vertical speed of the centre of mass (m/s)
  double max_airborne = 0;      ///< longest time with no box touching the ground (s)
  double max_depth = 0;         ///< deepest contact penetration (m)
  double max_joint_excess = 0;  ///< furthest any joint went beyond its limit (rad)
  double max_dock_gap = 0;      ///< furthest a docked part moved from its docked pose relative to its partner (m)
  int solver_messages = 0;      ///< ODE solver messages during the run
  /// one finer-step re-run: its step and the distance it covered (0 for a re-run that was itself rejected)
  struct FinerRun {
    double step = 0;      ///< (s)
    double distance = 0;  ///< (m)
  };
  /// the finer-step re-runs that ran, at step/2, step/4, ...; they stop at the first whose distance differs from
  /// `distance` by more than half_step_tolerance
  std::vector<FinerRun> finer_runs;
  /// the finer-step re-runs were due (an accepted distance above half_step_min) but left out, because the distance
  /// did not beat the bar evaluate_genes_for_best was given (locomotion.step_check_policy = "best")
  bool step_check_skipped = false;
  /// the run was ended before its end because an honesty check had fired (locomotion.stop_on_reject); its distance
  /// was not measured (0)
  bool stopped_early = false;
  // what the network pre-test measured (network and phase encodings; -1 when it did not run or not to the end)
  double pretest_peak = -1;    ///< largest |x| of any oscillator over the pre-test's second half (rad)
  double pretest_growth = -1;  ///< largest amplitude A_k / sqrt(E_k) over the pre-test's second half (1)
  /// phase encoding: the largest |phase difference - target| of an adaptive link at the pre-test's end (cycles)
  double pretest_phase_error = -1;
};

/// sees the physics of one evaluation (not that of the finer-step re-runs), for recording it: `begin` once the group's
/// World exists, before its first step; `step` after every physics step; `end` before the World goes away. It
/// must only read the world: an observed evaluation takes the very same steps as one without.
struct GaitObserver {
  virtual ~GaitObserver() = default;
  virtual void begin(const World&) {}
  virtual void step(const World&) {}
  virtual void end(const World&) {}
};

/// run one gait on a stood group (see group.hpp stand_group): settle, blend from holding to the oscillators over
/// locomotion.transition, then measure over locomotion.eval_time. Network encodings first run the oscillators alone
/// for locomotion.pretest_cycles: a diverging or saturating network scores 0 without touching the physics.
/// Deterministic: the same inputs give the same Evaluation bit for bit.
Evaluation evaluate_gait(const Scenario& s, const WorldState& group, const Gait& gait,
                         GaitObserver* observer = nullptr);

/// the same from genes
Evaluation evaluate_genes(const Scenario& s, const WorldState& group, Encoding e, const std::vector<double>& genes,
                          GaitObserver* observer = nullptr);

/// the same, with the finer-step re-runs only for a distance that beats `best` (the best fitness an optimiser had
/// before this gait's batch): below it they are skipped (Evaluation::step_check_skipped) and the full-step distance
/// is the fitness. An optimiser with locomotion.step_check_policy = "best" evaluates through this; such a gait
/// cannot become the run's best, so every best is fully checked. best = -infinity checks as evaluate_genes does.
Evaluation evaluate_genes_for_best(const Scenario& s, const WorldState& group, Encoding e,
                                   const std::vector<double>& genes, double best);

}  // namespace modloco
