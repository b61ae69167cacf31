// The seed's algorithms one step at a time, on hand-made pagmo populations: the GA's breeding and
// steady-state replacement, the annealing schedule and acceptance, and random search's per-module streams.
#include "modloco/optim/algorithms.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <pagmo/algorithm.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>
#include <set>

#include "optim/uda.hpp"

using namespace modloco::optim;
using modloco::optim::detail::BoltzmannAnnealing;
using modloco::optim::detail::RandomSearch;
using modloco::optim::detail::SteadyStateGa;

namespace {

// a pagmo problem (minimised) that answers a fixed value and remembers what it was asked
struct Probe {
  std::size_t dim = 4;
  double value = 0;
  std::shared_ptr<std::vector<pagmo::vector_double>> asked =
      std::make_shared<std::vector<pagmo::vector_double>>();
  pagmo::vector_double fitness(const pagmo::vector_double& x) const {
    asked->push_back(x);
    return {value};
  }
  pagmo::vector_double batch_fitness(const pagmo::vector_double& dvs) const {
    pagmo::vector_double f;
    for (std::size_t i = 0; i < dvs.size(); i += dim) {
      asked->emplace_back(dvs.begin() + static_cast<std::ptrdiff_t>(i),
                          dvs.begin() + static_cast<std::ptrdiff_t>(i + dim));
      f.push_back(value);
    }
    return f;
  }
  std::pair<pagmo::vector_double, pagmo::vector_double> get_bounds() const {
    return {pagmo::vector_double(dim, 0.0), pagmo::vector_double(dim, 1.0)};
  }
};

// 100 individuals; individual i has minimised fitness i and genes i/1000 + g/10 (distinct in every gene)
pagmo::population ranked_population(const Probe& probe) {
  pagmo::population pop{pagmo::problem{probe}, 0u, 1u};
  for (int i = 0; i < 100; ++i) {
    pagmo::vector_double x(probe.dim);
    for (std::size_t g = 0; g < probe.dim; ++g) x[g] = i / 1000.0 + g / 10.0;
    pop.push_back(x, {static_cast<double>(i)});
  }
  return pop;
}

// the seed's GA with mutation certain, so no child is a plain copy of a parent (copies are tested apart)
SteadyStateGa::Params every_child_new() {
  SteadyStateGa::Params p;
  p.pm = 1;
  return p;
}

std::multiset<double> fitnesses(const pagmo::population& pop) {
  std::multiset<double> s;
  for (const auto& f : pop.get_f()) s.insert(f[0]);
  return s;
}

}  // namespace

TEST(OptimGa, ChildrenWorseThanEveryoneReplaceNobody) {
  Probe probe;
  probe.value = 1000;  // every child is worse than the worst (99)
  pagmo::population pop = ranked_population(probe);
  const auto before_x = pop.get_x();
  pop = SteadyStateGa(every_child_new(), 7).evolve(pop);
  EXPECT_EQ(pop.get_x(), before_x);
  EXPECT_EQ(fitnesses(pop), fitnesses(ranked_population(probe)));
  EXPECT_EQ(probe.asked->size(), 70u);  // the 70 children, as one batch
}

TEST(OptimGa, ChildrenReplaceOnlyTheWorseHalf) {
  Probe probe;
  probe.value = 49.5;  // better than 50..99, worse than 0..49
  pagmo::population pop = ranked_population(probe);
  pop = SteadyStateGa(every_child_new(), 7).evolve(pop);
  std::multiset<double> want;
  for (int i = 0; i < 50; ++i) want.insert(i);
  for (int i = 0; i < 50; ++i) want.insert(49.5);  // the first 50 children; the other 20 beat nobody strictly
  EXPECT_EQ(fitnesses(pop), want);
}

TEST(OptimGa, BetterChildrenReplaceTheWorst70AndKeepTheBest30) {
  Probe probe;
  probe.value = -1;
  pagmo::population pop = ranked_population(probe);
  pop = SteadyStateGa(every_child_new(), 7).evolve(pop);
  std::multiset<double> want;
  for (int i = 0; i < 30; ++i) want.insert(i);
  for (int i = 0; i < 70; ++i) want.insert(-1);
  EXPECT_EQ(fitnesses(pop), want);
}

TEST(OptimGa, ChildrenAreBredFromTheBest30Only) {
  Probe probe;
  probe.value = 1000;
  SteadyStateGa::Params p;
  p.pm = 0;  // without mutation every gene of a child comes from a parent
  pagmo::population pop = ranked_population(probe);
  SteadyStateGa(p, 11).evolve(pop);
  ASSERT_GT(probe.asked->size(), 0u);
  std::size_t crossed = 0;
  for (const auto& c : *probe.asked) {
    std::set<int> donors;
    for (std::size_t g = 0; g < c.size(); ++g) {
      const int i = static_cast<int>(std::lround((c[g] - g / 10.0) * 1000));
      EXPECT_GE(i, 0);
      EXPECT_LT(i, 30) << "gene " << g << " comes from individual " << i << ", not one of the best 30";
      donors.insert(i);
    }
    EXPECT_LE(donors.size(), 2u);
    crossed += donors.size() == 2;
  }
  EXPECT_GT(crossed, 0u);  // uniform crossover did mix genes of two parents
}

TEST(OptimGa, CopiesOfParentsAreNotEvaluatedAgain) {
  Probe probe;
  probe.value = -5;  // would beat everyone, if it were ever asked
  SteadyStateGa::Params p;
  p.pc = 0;
  p.pm = 0;
  pagmo::population pop = ranked_population(probe);
  SteadyStateGa ga(p, 3);
  pop = ga.evolve(pop);
  EXPECT_TRUE(probe.asked->empty());
  EXPECT_EQ(ga.last_evaluated(), 0u);
  // the copies carry their parents' fitness, so they displace the worst 70 with duplicates of the best 30
  for (const auto& f : pop.get_f()) EXPECT_LT(f[0], 30);
}

TEST(OptimGa, SeedMutationRedrawsOneGeneWithProbabilityPm) {
  Probe probe;
  probe.dim = 20;
  probe.value = 1000;
  SteadyStateGa::Params p;
  p.pc = 0;  // children are copies of their parents unless mutated
  p.pm = 0.5;
  p.children = 100;
  for (int gen = 0; gen < 10; ++gen) {
    pagmo::population pop = ranked_population(probe);
    SteadyStateGa(p, 100 + gen).evolve(pop);
  }
  // every evaluated child is a parent with exactly one gene changed; about half the children were mutated
  const std::size_t asked = probe.asked->size();
  EXPECT_NEAR(static_cast<double>(asked) / 1000.0, 0.5, 0.08);
  for (const auto& c : *probe.asked) {
    int off = 0;
    std::map<int, int> votes;
    for (std::size_t g = 0; g < c.size(); ++g)
      ++votes[static_cast<int>(std::lround((c[g] - g / 10.0) * 1000))];
    int top = 0;
    for (auto& [i, n] : votes) top = std::max(top, n);
    off = static_cast<int>(c.size()) - top;
    EXPECT_EQ(off, 1);
  }
}

TEST(OptimGa, RefusesBadParameters) {
  SteadyStateGa::Params p;
  p.pm = 1.5;
  try {
    SteadyStateGa(p, 1);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("pm must be in [0, 1]"), std::string::npos);
  }
  p = {};
  p.parents = 1;
  EXPECT_THROW(SteadyStateGa(p, 1), std::invalid_argument);
  Probe probe;
  pagmo::population small{pagmo::problem{probe}, 10u, 1u};
  EXPECT_THROW(SteadyStateGa({}, 1).evolve(small), std::invalid_argument);  // 10 < 30 parents
}

TEST(OptimSa, TemperatureIsT0OverLnK) {
  EXPECT_DOUBLE_EQ(boltzmann_temperature(0.022, 2), 0.022 / std::log(2.0));
  EXPECT_DOUBLE_EQ(boltzmann_temperature(0.022, 100), 0.022 / std::log(100.0));
  EXPECT_THROW(boltzmann_temperature(0.022, 1), std::invalid_argument);
  // the algorithm walks the same schedule, one level of 25 evaluations per evolve
  Probe probe;
  pagmo::population pop{pagmo::problem{probe}, 1u, 1u};
  probe.asked->clear();
  BoltzmannAnnealing sa({}, 5);
  for (std::uint64_t k = 2; k < 12; ++k) {
    EXPECT_EQ(sa.next_level(), k);
    pop = sa.evolve(pop);
    EXPECT_EQ(sa.last_temperature(), 0.022 / std::log(static_cast<double>(k)));
    EXPECT_EQ(probe.asked->size(), 25 * (k - 1));
  }
  BoltzmannAnnealing::Params p;
  p.k0 = 1;
  EXPECT_THROW(BoltzmannAnnealing(p, 1), std::invalid_argument);
}

TEST(OptimSa, AcceptanceIsTheLogisticOfDeltaEOverT) {
  const double t = 0.03;
  EXPECT_EQ(boltzmann_acceptance(0, t), 0.5);
  for (double de : {-0.1, -0.01, 0.002, 0.05, 0.3}) {
    EXPECT_DOUBLE_EQ(boltzmann_acceptance(de, t), 1 / (1 + std::exp(de / t)));
    EXPECT_NEAR(boltzmann_acceptance(de, t) + boltzmann_acceptance(-de, t), 1, 1e-15);
  }
  EXPECT_GT(boltzmann_acceptance(-0.01, t), 0.5);  // an improvement (energy falls) is likelier than not
  EXPECT_LT(boltzmann_acceptance(0.01, t), 0.5);
  EXPECT_EQ(boltzmann_acceptance(1e6, t), 0.0);  // overflow gives 0, not NaN
  EXPECT_EQ(boltzmann_acceptance(-1e6, t), 1.0);
  EXPECT_THROW(boltzmann_acceptance(0, 0), std::invalid_argument);
}

TEST(OptimSa, FlatEnergyAcceptsHalfTheMoves) {
  // with dE = 0 every proposal has h = 1/2: the walk must move about half the time
  Probe probe;
  pagmo::population pop{pagmo::problem{probe}, 1u, 1u};
  BoltzmannAnnealing sa({}, 9);
  unsigned accepted = 0;
  for (int level = 0; level < 40; ++level) {
    pop = sa.evolve(pop);
    accepted += sa.last_accepted();
  }
  EXPECT_NEAR(accepted / 1000.0, 0.5, 0.06);
}

TEST(OptimSa, ProposalsHaveVarianceT) {
  // every proposal is refused (its energy is enormous), so all start from 0.5: steps must be N(0, T(2))
  Probe probe;
  probe.dim = 1;
  probe.value = 1e9;
  pagmo::population pop{pagmo::problem{probe}, 0u, 1u};
  pop.push_back({0.5}, {0.0});
  BoltzmannAnnealing::Params p;
  p.t0 = 1e-4;  // sd 0.012: no step reaches a bound
  p.per_level = 20000;
  BoltzmannAnnealing sa(p, 4);
  pop = sa.evolve(pop);
  EXPECT_EQ(sa.last_accepted(), 0u);
  EXPECT_EQ(pop.get_x()[0][0], 0.5);
  const double t = 1e-4 / std::log(2.0);
  double sum = 0, sum2 = 0;
  for (const auto& y : *probe.asked) {
    sum += y[0] - 0.5;
    sum2 += (y[0] - 0.5) * (y[0] - 0.5);
  }
  const double n = static_cast<double>(probe.asked->size());
  ASSERT_EQ(n, 20000);
  EXPECT_NEAR(sum / n, 0, 5 * std::sqrt(t / n));
  EXPECT_NEAR(sum2 / n / t, 1, 0.05);  // the sample variance's relative error is sqrt(2/n) = 1%
}

TEST(OptimRandom, EachBlockDrawsFromItsOwnStream) {
  // the first candidate's genes of block 0 do not depend on how the other genes are split
  auto first_candidate = [](std::vector<std::vector<std::size_t>> blocks) {
    Probe probe;
    probe.dim = 6;
    pagmo::population pop{pagmo::problem{probe}, 0u, 1u};
    pop.push_back(pagmo::vector_double(6, 0.5), {0.0});
    RandomSearch({}, std::move(blocks), 42).evolve(pop);
    return probe.asked->at(0);
  };
  const auto a = first_candidate({{0, 1}, {2, 3, 4, 5}});
  const auto b = first_candidate({{0, 1}, {2, 3}, {4, 5}});
  const auto c = first_candidate({{2, 3}, {0, 1}, {4, 5}});
  EXPECT_EQ(a[0], b[0]);
  EXPECT_EQ(a[1], b[1]);
  EXPECT_EQ(a[2], b[2]);                 // the second block starts with the same draws of stream 1 ...
  EXPECT_NE(a[4], b[4]);                 // ... but genes 4, 5 are block 2 in b, with stream 2
  EXPECT_NE(a[0], c[0]);                 // block 0 is now another module, with another stream
  for (double g : a) EXPECT_NE(g, 0.5);  // every module moved (block_probability 1)
}

TEST(OptimRandom, KeepsOnlyStrictImprovements) {
  Probe probe;
  probe.value = 0;  // equal to the current point: not kept
  pagmo::population pop{pagmo::problem{probe}, 0u, 1u};
  pop.push_back(pagmo::vector_double(4, 0.5), {0.0});
  RandomSearch::Params p;
  p.batch = 5;
  RandomSearch rs(p, {}, 1);
  for (int i = 0; i < 5; ++i) pop = rs.evolve(pop);
  EXPECT_EQ(pop.get_x()[0], pagmo::vector_double(4, 0.5));
  EXPECT_EQ(probe.asked->size(), 25u);
  probe.value = -1;
  pagmo::population pop2{pagmo::problem{probe}, 0u, 1u};
  pop2.push_back(pagmo::vector_double(4, 0.5), {0.0});
  pop2 = rs.evolve(pop2);
  EXPECT_NE(pop2.get_x()[0], pagmo::vector_double(4, 0.5));
  EXPECT_EQ(pop2.get_f()[0][0], -1);
}

TEST(OptimRandom, StepsStayInTheBoxByReflection) {
  using modloco::optim::detail::reflect;
  EXPECT_DOUBLE_EQ(reflect(0.3, 0, 1), 0.3);
  EXPECT_DOUBLE_EQ(reflect(-0.2, 0, 1), 0.2);
  EXPECT_DOUBLE_EQ(reflect(1.25, 0, 1), 0.75);
  EXPECT_DOUBLE_EQ(reflect(2.5, 0, 1), 0.5);
  EXPECT_DOUBLE_EQ(reflect(-1.75, 0, 1), 0.25);
  EXPECT_DOUBLE_EQ(reflect(7, 2, 2), 2);
}
