// Problem::fitness_given_best: every candidate of a batch is evaluated knowing the best fitness the run had before
// the batch (the gait problem's step_check_policy = "best" re-runs only a gait that beats it). The bar is a
// property of the batch, not of the order results come back in, so one or two workers give the same run.
#include <gtest/gtest.h>

#include <limits>

#include "modloco/optim/driver.hpp"
#include "optim/bridge.hpp"
#include "optim/surrogates.hpp"

using namespace modloco::optim;
using namespace optim_test;

namespace {
// fitness = the gene; a candidate that beats the bar costs 10 simulated seconds (its "re-runs"), one that does
// not costs 1, and the info says which bar it saw
Problem bar_problem() {
  Problem p;
  p.name = "bar1";
  p.lower = {0};
  p.upper = {1};
  p.sim_seconds = 1;
  p.fitness = [](const Genes& x) { return Evaluation{x[0], "", 10}; };
  p.fitness_given_best = [](const Genes& x, double best) {
    return Evaluation{x[0], x[0] > best ? "checked" : "", x[0] > best ? 10.0 : 1.0};
  };
  return p;
}
}  // namespace

TEST(OptimBestBar, EveryCandidateOfABatchSeesTheBestBeforeIt) {
  const Problem p = bar_problem();
  for (unsigned jobs : {1u, 2u}) {
    SCOPED_TRACE(jobs);
    auto ev = make_local_evaluator(p, jobs);
    detail::Ledger ledger(p, *ev);
    ledger.begin_step(detail::Ledger::Mode::direct);
    ledger.evaluate({{0.5}, {0.3}});  // before any result: both checked
    EXPECT_DOUBLE_EQ(ledger.sim_seconds(), 20);
    ledger.end_step();
    ledger.begin_step(detail::Ledger::Mode::direct);
    // the bar is 0.5 for all three: 0.6 is checked although 0.7 in the same batch beats it
    ledger.evaluate({{0.4}, {0.7}, {0.6}});
    EXPECT_DOUBLE_EQ(ledger.sim_seconds(), 20 + 1 + 10 + 10);
    ledger.end_step();
    ledger.begin_step(detail::Ledger::Mode::direct);
    ledger.evaluate({{0.65}});  // below 0.7: not checked
    EXPECT_DOUBLE_EQ(ledger.sim_seconds(), 42);
    ledger.end_step();
    EXPECT_DOUBLE_EQ(ledger.best().eval.fitness, 0.7);
    EXPECT_EQ(ledger.best().eval.info, "checked");
  }
}

// a whole run on a surrogate whose cost depends on the bar: the same files with one worker or two
TEST(OptimBestBar, OneOrTwoWorkersGiveTheSameRun) {
  Problem p = rastrigin(4);
  auto f = p.fitness;
  p.fitness_given_best = [f](const Genes& x, double best) {
    Evaluation e = f(x);
    e.sim_seconds = e.fitness > best ? 30 : 10;
    return e;
  };
  for (const std::string algo : {"ga", "random", "cmaes"}) {
    SCOPED_TRACE(algo);
    Settings s;
    s.algo = algo;
    s.seed = 5;
    s.budget_seconds = 4000;
    s.meta_json = R"({"config": {"group": "surrogate"}})";
    if (algo == "random") s.options = {{"batch", "4"}};
    const fs::path d1 = fresh_dir("bar_jobs1_" + algo), d2 = fresh_dir("bar_jobs2_" + algo);
    auto e1 = make_local_evaluator(p, 1);
    auto e2 = make_local_evaluator(p, 2);
    const RunResult r1 = run_optimisation(p, *e1, s, d1, false);
    const RunResult r2 = run_optimisation(p, *e2, s, d2, false);
    EXPECT_EQ(r1.evaluations, r2.evaluations);
    EXPECT_EQ(slurp(d1 / "log.csv"), slurp(d2 / "log.csv"));
    EXPECT_EQ(slurp(d1 / "best.json"), slurp(d2 / "best.json"));
    // the bar was used: some candidates did not beat it and cost 10, not 30
    EXPECT_LT(r1.sim_seconds, 30.0 * static_cast<double>(r1.evaluations));
    EXPECT_GT(r1.sim_seconds, 10.0 * static_cast<double>(r1.evaluations));
    if (!HasFailure()) {
      fs::remove_all(d1);
      fs::remove_all(d2);
    }
  }
}
