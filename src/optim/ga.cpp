// The seed's steady-state GA (§4.1.1) as a pagmo UDA.
#include <algorithm>
#include <cstring>
#include <numeric>
#include <stdexcept>

#include "optim/uda.hpp"

namespace modloco::optim::detail {

namespace {
bool same_bits(const pagmo::vector_double& a, const pagmo::vector_double& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}
void check_probability(const char* name, double v) {
  if (!(v >= 0 && v <= 1))
    throw std::invalid_argument(std::string("steady-state GA: ") + name + " must be in [0, 1], got " +
                                std::to_string(v));
}
}  // namespace

SteadyStateGa::SteadyStateGa(Params p, std::uint64_t seed) : p_(p), rng_(seed) {
  if (p_.parents < 2)
    throw std::invalid_argument("steady-state GA: parents must be at least 2, got " +
                                std::to_string(p_.parents));
  if (p_.children < 1)
    throw std::invalid_argument("steady-state GA: children must be at least 1, got " +
                                std::to_string(p_.children));
  check_probability("pc", p_.pc);
  check_probability("pm", p_.pm);
  check_probability("swap", p_.swap);
}

std::string SteadyStateGa::get_extra_info() const {
  return "\tparents: " + std::to_string(p_.parents) + "\n\tchildren: " + std::to_string(p_.children) +
         "\n\tpc: " + std::to_string(p_.pc) + "\n\tpm: " + std::to_string(p_.pm) +
         "\n\tswap: " + std::to_string(p_.swap) + "\n\tmutation: " + (p_.mutate_every_gene ? "gene" : "one") +
         "\n";
}

pagmo::population SteadyStateGa::evolve(pagmo::population pop) const {
  const pagmo::problem& prob = pop.get_problem();
  if (prob.get_nobj() != 1 || prob.get_nc() != 0)
    throw std::invalid_argument("steady-state GA: the problem must have one objective and no constraints");
  const std::size_t n = pop.size();
  if (n < p_.parents)
    throw std::invalid_argument("steady-state GA: the population (" + std::to_string(n) +
                                ") must be at least parents (" + std::to_string(p_.parents) + ")");
  if (n < p_.children)
    throw std::invalid_argument("steady-state GA: the population (" + std::to_string(n) +
                                ") must be at least children (" + std::to_string(p_.children) + ")");
  const auto bounds = prob.get_bounds();
  const auto& lo = bounds.first;
  const auto& hi = bounds.second;
  const std::size_t dim = lo.size();
  const auto& xs = pop.get_x();
  const auto& fs = pop.get_f();

  // rank: best (lowest, pagmo minimises) first, ties by index
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return fs[a][0] < fs[b][0]; });

  // breed: pairs of distinct parents drawn uniformly from the best `parents`
  struct Child {
    pagmo::vector_double x;
    double f;
    bool known;
  };
  std::vector<Child> kids;
  kids.reserve(p_.children + 1);
  auto mutate = [&](pagmo::vector_double& c) {
    if (p_.mutate_every_gene) {
      for (std::size_t g = 0; g < dim; ++g)
        if (rng_.bernoulli(p_.pm)) c[g] = rng_.uniform(lo[g], hi[g]);
    } else if (rng_.bernoulli(p_.pm)) {
      const std::size_t g = rng_.below(dim);
      c[g] = rng_.uniform(lo[g], hi[g]);
    }
  };
  while (kids.size() < p_.children) {
    const std::size_t ra = rng_.below(p_.parents);
    std::size_t rb = rng_.below(p_.parents - 1);
    if (rb >= ra) ++rb;
    const std::size_t a = order[ra], b = order[rb];
    pagmo::vector_double c1 = xs[a], c2 = xs[b];
    if (rng_.bernoulli(p_.pc))
      for (std::size_t g = 0; g < dim; ++g)
        if (rng_.bernoulli(p_.swap)) std::swap(c1[g], c2[g]);
    mutate(c1);
    mutate(c2);
    for (auto* c : {&c1, &c2}) {
      if (kids.size() == p_.children) break;
      Child k{std::move(*c), 0, false};
      if (same_bits(k.x, xs[a]))
        k = {std::move(k.x), fs[a][0], true};
      else if (same_bits(k.x, xs[b]))
        k = {std::move(k.x), fs[b][0], true};
      kids.push_back(std::move(k));
    }
  }

  // evaluate the new ones as one batch
  pagmo::vector_double dvs;
  std::vector<std::size_t> fresh;
  for (std::size_t i = 0; i < kids.size(); ++i)
    if (!kids[i].known) {
      fresh.push_back(i);
      dvs.insert(dvs.end(), kids[i].x.begin(), kids[i].x.end());
    }
  last_evaluated_ = fresh.size();
  if (!fresh.empty()) {
    const pagmo::vector_double fv = bfe_(prob, dvs);
    for (std::size_t j = 0; j < fresh.size(); ++j) {
      kids[fresh[j]].f = fv[j];
      kids[fresh[j]].known = true;
    }
  }

  // steady-state replacement: each child, in the order bred, replaces the current worst if strictly better
  // (the worst is the highest value; among equals the last index)
  for (auto& k : kids) {
    std::size_t worst = 0;
    for (std::size_t i = 1; i < n; ++i)
      if (pop.get_f()[i][0] >= pop.get_f()[worst][0]) worst = i;
    if (k.f < pop.get_f()[worst][0]) pop.set_xf(worst, k.x, {k.f});
  }
  return pop;
}

}  // namespace modloco::optim::detail

PAGMO_S11N_ALGORITHM_IMPLEMENT(modloco::optim::detail::SteadyStateGa)
