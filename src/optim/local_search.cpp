// The seed's local algorithms (§4.2 random search, §4.3 Boltzmann annealing) as pagmo UDAs.
#include <cmath>
#include <cstring>
#include <stdexcept>

#include "modloco/optim/algorithms.hpp"
#include "optim/uda.hpp"

namespace modloco::optim {

double boltzmann_temperature(double t0, std::uint64_t k) {
  if (k < 2)
    throw std::invalid_argument("Boltzmann annealing: k must be at least 2 (ln 1 = 0), got " +
                                std::to_string(k));
  return t0 / std::log(static_cast<double>(k));
}

double boltzmann_acceptance(double delta_e, double t) {
  if (!(t > 0))
    throw std::invalid_argument("Boltzmann annealing: the temperature must be > 0, got " + std::to_string(t));
  // exp overflows to +inf for a much worse move, giving exactly 0; a much better one gives exactly 1
  return 1.0 / (1.0 + std::exp(delta_e / t));
}

namespace detail {

double reflect(double v, double lo, double hi) {
  if (!(hi > lo)) return lo;
  const double w = hi - lo;
  double y = std::fmod(v - lo, 2 * w);
  if (y < 0) y += 2 * w;
  if (y > w) y = 2 * w - y;
  const double r = lo + y;
  return r < lo ? lo : (r > hi ? hi : r);
}

namespace {
void single_objective(const pagmo::problem& prob, const char* who) {
  if (prob.get_nobj() != 1 || prob.get_nc() != 0)
    throw std::invalid_argument(std::string(who) +
                                ": the problem must have one objective and no constraints");
}
void one_individual(const pagmo::population& pop, const char* who) {
  if (pop.size() != 1)
    throw std::invalid_argument(std::string(who) +
                                ": the population must hold exactly 1 individual (the current " +
                                "point), got " + std::to_string(pop.size()));
}
}  // namespace

RandomSearch::RandomSearch(Params p, std::vector<std::vector<std::size_t>> blocks, std::uint64_t seed)
    : p_(p), blocks_(std::move(blocks)), seed_(seed) {
  if (!(p_.sigma > 0) || !std::isfinite(p_.sigma))
    throw std::invalid_argument("random search: sigma must be finite and > 0, got " +
                                std::to_string(p_.sigma));
  if (p_.batch < 1) throw std::invalid_argument("random search: batch must be at least 1, got 0");
  if (!(p_.block_probability > 0 && p_.block_probability <= 1))
    throw std::invalid_argument("random search: block_probability must be in (0, 1], got " +
                                std::to_string(p_.block_probability));
  for (std::size_t b = 0; b < blocks_.size(); ++b)
    if (blocks_[b].empty())
      throw std::invalid_argument("random search: block " + std::to_string(b) + " is empty");
  if (!blocks_.empty()) ensure_streams(0);
}

void RandomSearch::ensure_streams(std::size_t dim) const {
  if (blocks_.empty()) {
    blocks_.resize(1);
    for (std::size_t g = 0; g < dim; ++g) blocks_[0].push_back(g);
  }
  if (rngs_.size() != blocks_.size()) {
    rngs_.clear();
    for (std::size_t b = 0; b < blocks_.size(); ++b)
      rngs_.emplace_back(derive_seed(seed_, b, "random search block"));
  }
}

std::string RandomSearch::get_extra_info() const {
  return "\tsigma: " + std::to_string(p_.sigma) + "\n\tbatch: " + std::to_string(p_.batch) +
         "\n\tblock_probability: " + std::to_string(p_.block_probability) +
         "\n\tblocks: " + std::to_string(blocks_.size()) + "\n";
}

pagmo::population RandomSearch::evolve(pagmo::population pop) const {
  const pagmo::problem& prob = pop.get_problem();
  single_objective(prob, "random search");
  one_individual(pop, "random search");
  const auto bounds = prob.get_bounds();
  const auto& lo = bounds.first;
  const auto& hi = bounds.second;
  const std::size_t dim = lo.size();
  ensure_streams(dim);
  for (const auto& blk : blocks_)
    for (std::size_t g : blk)
      if (g >= dim)
        throw std::invalid_argument("random search: a block names gene " + std::to_string(g) + " of " +
                                    std::to_string(dim));
  const pagmo::vector_double x0 = pop.get_x()[0];
  const double f0 = pop.get_f()[0][0];

  std::vector<pagmo::vector_double> cands(p_.batch, x0);
  std::vector<bool> changed(p_.batch, false);
  for (std::size_t c = 0; c < p_.batch; ++c)
    for (std::size_t b = 0; b < blocks_.size(); ++b) {
      Rng& r = rngs_[b];
      if (p_.block_probability < 1 && !r.bernoulli(p_.block_probability)) continue;
      changed[c] = true;
      for (std::size_t g : blocks_[b])
        cands[c][g] = reflect(x0[g] + p_.sigma * (hi[g] - lo[g]) * r.normal(), lo[g], hi[g]);
    }
  pagmo::vector_double dvs;
  std::vector<std::size_t> fresh;
  for (std::size_t c = 0; c < p_.batch; ++c)
    if (changed[c] && std::memcmp(cands[c].data(), x0.data(), dim * sizeof(double)) != 0) {
      fresh.push_back(c);
      dvs.insert(dvs.end(), cands[c].begin(), cands[c].end());
    }
  if (fresh.empty()) return pop;
  const pagmo::vector_double fv = bfe_(prob, dvs);
  std::size_t best = 0;
  for (std::size_t j = 1; j < fresh.size(); ++j)
    if (fv[j] < fv[best]) best = j;
  if (fv[best] < f0) pop.set_xf(0, cands[fresh[best]], {fv[best]});
  return pop;
}

BoltzmannAnnealing::BoltzmannAnnealing(Params p, std::uint64_t seed) : p_(p), k_(p.k0), rng_(seed) {
  if (!(p_.t0 > 0) || !std::isfinite(p_.t0))
    throw std::invalid_argument("Boltzmann annealing: t0 must be finite and > 0, got " +
                                std::to_string(p_.t0));
  if (p_.per_level < 1)
    throw std::invalid_argument("Boltzmann annealing: per_level must be at least 1, got 0");
  if (p_.k0 < 2)
    throw std::invalid_argument("Boltzmann annealing: k0 must be at least 2 (T = T0 / ln k), got " +
                                std::to_string(p_.k0));
  if (!(p_.step_scale > 0) || !std::isfinite(p_.step_scale))
    throw std::invalid_argument("Boltzmann annealing: step_scale must be finite and > 0, got " +
                                std::to_string(p_.step_scale));
}

std::string BoltzmannAnnealing::get_extra_info() const {
  return "\tt0: " + std::to_string(p_.t0) + "\n\tper_level: " + std::to_string(p_.per_level) +
         "\n\tnext k: " + std::to_string(k_) + "\n\tstep_scale: " + std::to_string(p_.step_scale) + "\n";
}

pagmo::population BoltzmannAnnealing::evolve(pagmo::population pop) const {
  const pagmo::problem& prob = pop.get_problem();
  single_objective(prob, "Boltzmann annealing");
  one_individual(pop, "Boltzmann annealing");
  const auto bounds = prob.get_bounds();
  const auto& lo = bounds.first;
  const auto& hi = bounds.second;
  const std::size_t dim = lo.size();
  pagmo::vector_double x = pop.get_x()[0];
  double e0 = pop.get_f()[0][0];
  const double t = boltzmann_temperature(p_.t0, k_);
  const double sd = p_.step_scale * std::sqrt(t);
  unsigned accepted = 0;
  pagmo::vector_double y(dim);
  for (unsigned i = 0; i < p_.per_level; ++i) {
    for (std::size_t g = 0; g < dim; ++g)
      y[g] = reflect(x[g] + sd * (hi[g] - lo[g]) * rng_.normal(), lo[g], hi[g]);
    const double e1 = prob.fitness(y)[0];
    if (rng_.uniform() < boltzmann_acceptance(e1 - e0, t)) {
      x = y;
      e0 = e1;
      ++accepted;
    }
  }
  pop.set_xf(0, x, {e0});
  last_t_ = t;
  last_accepted_ = accepted;
  ++k_;
  return pop;
}

}  // namespace detail
}  // namespace modloco::optim

PAGMO_S11N_ALGORITHM_IMPLEMENT(modloco::optim::detail::RandomSearch)
PAGMO_S11N_ALGORITHM_IMPLEMENT(modloco::optim::detail::BoltzmannAnnealing)
