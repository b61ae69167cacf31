#pragma once
// The seed's algorithms as pagmo user-defined algorithms (UDAs): each evolve() is one step (a generation, a
// random-search draw, an annealing level) on a pagmo population, minimising like every pagmo algorithm. They
// draw their random numbers from modloco::Rng, whose state is serialised with them, and evaluate through a
// pagmo bfe (by default the problem's own batch_fitness), so a batch goes to all workers at once.
#include <cstddef>
#include <cstdint>
#include <pagmo/algorithm.hpp>
#include <pagmo/bfe.hpp>
#include <pagmo/population.hpp>
#include <pagmo/s11n.hpp>
#include <string>
#include <vector>

#include "modloco/rng.hpp"

namespace modloco::optim::detail {

/// mirror `v` back into [lo, hi] as often as needed (keeps a symmetric proposal symmetric)
double reflect(double v, double lo, double hi);

/// the seed's steady-state GA (§4.1.1)
class SteadyStateGa {
 public:
  struct Params {
    unsigned parents = 30;   ///< the best individuals children are bred from; seed: 30% of 100
    unsigned children = 70;  ///< children per generation; seed: 70
    double pc = 0.9;         ///< probability a pair of parents is crossed over (else copied); seed: 0.9
    double pm = 0.05;        ///< mutation probability; seed: 0.05
    double swap = 0.5;       ///< uniform crossover: chance each gene is exchanged; seed: 1/2
    bool mutate_every_gene = false;  ///< false: with probability pm one random gene of a child is redrawn
                                     ///< (the seed's "randomly selects a position"); true: each gene with pm
    template <class Archive>
    void serialize(Archive& ar, unsigned) {
      ar& parents;
      ar& children;
      ar& pc;
      ar& pm;
      ar& swap;
      ar& mutate_every_gene;
    }
  };

  SteadyStateGa() : SteadyStateGa(Params{}, 0) {}
  /// throws std::invalid_argument naming a bad parameter
  SteadyStateGa(Params p, std::uint64_t seed);

  /// one generation: `children` children of the best `parents`, evaluated as one batch; each child in turn
  /// replaces the current worst individual if it is strictly better. A child identical to one of its parents
  /// (no crossover and no mutation) has that parent's fitness and is not evaluated again.
  pagmo::population evolve(pagmo::population pop) const;
  void set_bfe(const pagmo::bfe& b) { bfe_ = b; }
  std::string get_name() const { return "modloco steady-state GA (seed 4.1.1)"; }
  std::string get_extra_info() const;
  const Params& params() const { return p_; }
  /// children evaluated by the last evolve (the others were copies of a parent)
  std::size_t last_evaluated() const { return last_evaluated_; }

  template <class Archive>
  void serialize(Archive& ar, unsigned) {
    ar& p_;
    auto st = rng_.state();
    for (auto& w : st) ar& w;
    rng_.set_state(st);
    ar& bfe_;
  }

 private:
  Params p_;
  mutable Rng rng_;
  pagmo::bfe bfe_;
  mutable std::size_t last_evaluated_ = 0;
};

/// local random search (seed §4.2): every block (module) draws its genes from a Gaussian around the current
/// best, from its own random stream; the new candidate is kept if strictly better. The population holds one
/// individual, the current best.
class RandomSearch {
 public:
  struct Params {
    double sigma = 0.1;  ///< standard deviation of a gene's step, as a share of its range; seed silent
    unsigned batch = 1;  ///< candidates drawn around the best per step; the best of them is kept
                         ///< if it beats the current one; seed: 1
    double block_probability = 1;  ///< chance a block draws new genes in a candidate; seed: every module, 1
    template <class Archive>
    void serialize(Archive& ar, unsigned) {
      ar& sigma;
      ar& batch;
      ar& block_probability;
    }
  };

  RandomSearch() : RandomSearch(Params{}, {}, 0) {}
  /// `blocks` partitions the genes (empty: one block of every gene, fixed at the first evolve)
  RandomSearch(Params p, std::vector<std::vector<std::size_t>> blocks, std::uint64_t seed);

  pagmo::population evolve(pagmo::population pop) const;
  void set_bfe(const pagmo::bfe& b) { bfe_ = b; }
  std::string get_name() const { return "modloco local random search (seed 4.2)"; }
  std::string get_extra_info() const;

  template <class Archive>
  void serialize(Archive& ar, unsigned) {
    ar& p_;
    ar& blocks_;
    ar& seed_;
    std::size_t n = rngs_.size();
    ar& n;
    rngs_.resize(n);
    for (auto& r : rngs_) {
      auto st = r.state();
      for (auto& w : st) ar& w;
      r.set_state(st);
    }
    ar& bfe_;
  }

 private:
  void ensure_streams(std::size_t dim) const;
  Params p_;
  mutable std::vector<std::vector<std::size_t>> blocks_;
  std::uint64_t seed_ = 0;
  mutable std::vector<Rng> rngs_;  // one per block
  pagmo::bfe bfe_;
};

/// Boltzmann annealing (seed §4.3), minimising the energy E = -fitness. One evolve is one temperature level
/// k: `per_level` proposals x1 = x0 + N(0, T) per gene (scaled by the gene's range, reflected into the box),
/// each accepted with h = 1 / (1 + exp((E1 - E0) / T)), T = T0 / ln k; then k increases. The population holds
/// one individual, the current state.
class BoltzmannAnnealing {
 public:
  struct Params {
    double t0 = 0.022;        ///< T0 of T(k) = T0 / ln k; seed: 0.022
    unsigned per_level = 25;  ///< evaluations per temperature level; seed: 25
    std::uint64_t k0 = 2;     ///< the first k (ln 1 = 0, so at least 2); seed silent
    double step_scale = 1;    ///< proposal standard deviation = step_scale sqrt(T) range; seed: 1
    template <class Archive>
    void serialize(Archive& ar, unsigned) {
      ar& t0;
      ar& per_level;
      ar& k0;
      ar& step_scale;
    }
  };

  BoltzmannAnnealing() : BoltzmannAnnealing(Params{}, 0) {}
  BoltzmannAnnealing(Params p, std::uint64_t seed);

  pagmo::population evolve(pagmo::population pop) const;
  std::string get_name() const { return "modloco Boltzmann annealing (seed 4.3)"; }
  std::string get_extra_info() const;
  /// the k of the next level
  std::uint64_t next_level() const { return k_; }
  /// temperature of the last level run (0 before the first)
  double last_temperature() const { return last_t_; }
  /// proposals accepted in the last level
  unsigned last_accepted() const { return last_accepted_; }

  template <class Archive>
  void serialize(Archive& ar, unsigned) {
    ar& p_;
    ar& k_;
    ar& last_t_;
    ar& last_accepted_;
    auto st = rng_.state();
    for (auto& w : st) ar& w;
    rng_.set_state(st);
  }

 private:
  Params p_;
  mutable std::uint64_t k_;
  mutable double last_t_ = 0;
  mutable unsigned last_accepted_ = 0;
  mutable Rng rng_;
};

}  // namespace modloco::optim::detail

PAGMO_S11N_ALGORITHM_EXPORT_KEY(modloco::optim::detail::SteadyStateGa)
PAGMO_S11N_ALGORITHM_EXPORT_KEY(modloco::optim::detail::RandomSearch)
PAGMO_S11N_ALGORITHM_EXPORT_KEY(modloco::optim::detail::BoltzmannAnnealing)
