// The problem seam and the batch evaluators: validation names what is wrong, worker processes give the very
// bits a serial evaluation gives, in input order, and a dead or failing worker is an error naming the
// candidate.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <cstring>
#include <stdexcept>

#include "modloco/optim/problem.hpp"
#include "modloco/rng.hpp"
#include "optim/surrogates.hpp"

using namespace modloco::optim;
using optim_test::sphere;

namespace {

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "(no exception)";
}

// a fitness whose value depends on every bit of every gene and on transcendental functions, plus an info text
Problem wiggly(std::size_t d) {
  Problem p = sphere(d);
  p.name = "wiggly";
  p.fitness = [](const Genes& x) {
    double s = 0;
    for (std::size_t i = 0; i < x.size(); ++i) s += std::sin(13.1 * x[i] + i) * std::exp(-x[i]) / (1 + i);
    return Evaluation{s, "n=" + std::to_string(x.size()) + " s=" + std::to_string(s), 5 + x[0]};
  };
  return p;
}

std::vector<Genes> random_candidates(std::size_t n, std::size_t d, std::uint64_t seed) {
  modloco::Rng r(seed);
  std::vector<Genes> v(n, Genes(d));
  for (auto& x : v)
    for (auto& g : x) g = r.uniform();
  return v;
}

}  // namespace

TEST(OptimProblem, ValidationNamesWhatIsWrong) {
  Problem ok = sphere(3);
  EXPECT_NO_THROW(validate(ok));

  Problem p = ok;
  p.upper[1] = -1;
  EXPECT_NE(message_of([&] { validate(p); }).find("gene 1 has lower 0 > upper -1"), std::string::npos);
  p = ok;
  p.upper.pop_back();
  EXPECT_NE(message_of([&] { validate(p); }).find("lower has 3 bounds but upper has 2"), std::string::npos);
  p = ok;
  p.sim_seconds = 0;
  EXPECT_NE(message_of([&] { validate(p); }).find("sim_seconds"), std::string::npos);
  p = ok;
  p.fitness = nullptr;
  EXPECT_NE(message_of([&] { validate(p); }).find("no fitness"), std::string::npos);
  p = ok;
  p.blocks = {{0, 1}, {1, 2}};
  EXPECT_NE(message_of([&] { validate(p); }).find("gene 1 is in block 0 and in block 1"), std::string::npos);
  p.blocks = {{0, 1}};
  EXPECT_NE(message_of([&] { validate(p); }).find("gene 2 is in no block"), std::string::npos);
  p.blocks = {{0, 1, 2}, {}};
  EXPECT_NE(message_of([&] { validate(p); }).find("block 1 is empty"), std::string::npos);
  p.blocks = {{0, 1, 7}};
  EXPECT_NE(message_of([&] { validate(p); }).find("names gene 7"), std::string::npos);
  EXPECT_THROW(make_local_evaluator(ok, 0), std::invalid_argument);
}

TEST(OptimEvaluator, WorkersGiveTheSerialBitsInInputOrder) {
  const Problem p = wiggly(7);
  const auto cands = random_candidates(41, 7, 3);
  SerialEvaluator serial(p);
  ProcessEvaluator procs(p, 3);
  EXPECT_EQ(procs.concurrency(), 3u);
  const auto a = serial.evaluate(cands);
  for (int round = 0; round < 2; ++round) {  // the workers stay usable between batches
    const auto b = procs.evaluate(cands);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(std::memcmp(&a[i].fitness, &b[i].fitness, sizeof(double)), 0) << "candidate " << i;
      EXPECT_EQ(std::memcmp(&a[i].sim_seconds, &b[i].sim_seconds, sizeof(double)), 0) << "candidate " << i;
      EXPECT_EQ(a[i].info, b[i].info);
    }
  }
  EXPECT_TRUE(procs.evaluate({}).empty());
}

TEST(OptimEvaluator, DefaultCostIsFilledIn) {
  Problem p = sphere(2, 17.5);
  SerialEvaluator s(p);
  ProcessEvaluator w(p, 2);
  EXPECT_EQ(s.evaluate({{0.1, 0.2}})[0].sim_seconds, 17.5);
  EXPECT_EQ(w.evaluate({{0.1, 0.2}})[0].sim_seconds, 17.5);
}

TEST(OptimEvaluator, ADeadWorkerIsAnErrorNamingItsCandidate) {
  Problem p = sphere(2);
  p.fitness = [](const Genes& x) {
    if (x[0] == 0.777) ::raise(SIGKILL);
    return Evaluation{x[0], "", -1};
  };
  ProcessEvaluator w(p, 2);
  std::vector<Genes> c(8, Genes{0.1, 0.1});
  c[5][0] = 0.777;
  const std::string m = message_of([&] { w.evaluate(c); });
  EXPECT_NE(m.find("candidate 5 of 8"), std::string::npos) << m;
  EXPECT_NE(m.find("killed by signal 9"), std::string::npos) << m;
  EXPECT_NE(message_of([&] { w.evaluate({{0.1, 0.1}}); }).find("cannot be used again"), std::string::npos);
}

TEST(OptimEvaluator, AFailingFitnessIsAnErrorAndTheWorkersStayUsable) {
  Problem p = sphere(2);
  p.fitness = [](const Genes& x) {
    if (x[0] == 0.5) throw std::runtime_error("group flew away");
    if (x[0] == 0.25) return Evaluation{std::nan(""), "", -1};
    return Evaluation{x[0], "", -1};
  };
  for (unsigned jobs : {1u, 2u}) {
    auto ev = make_local_evaluator(p, jobs);
    std::string m = message_of([&] { ev->evaluate({{0.1, 0}, {0.2, 0}, {0.5, 0}, {0.3, 0}}); });
    EXPECT_NE(m.find("candidate 2 of 4"), std::string::npos) << m;
    EXPECT_NE(m.find("group flew away"), std::string::npos) << m;
    m = message_of([&] { ev->evaluate({{0.25, 0}}); });
    EXPECT_NE(m.find("candidate 0 of 1"), std::string::npos) << m;
    EXPECT_NE(m.find("must be finite"), std::string::npos) << m;
    EXPECT_EQ(ev->evaluate({{0.1, 0}, {0.2, 0}})[1].fitness, 0.2);
  }
}

TEST(OptimEvaluator, WorkersIgnoreInterruptsAndExitWithTheEvaluator) {
  const Problem p = sphere(2);
  std::vector<int> pids;
  {
    ProcessEvaluator w(p, 2);
    pids = w.worker_pids();
    ASSERT_EQ(pids.size(), 2u);
    for (int pid : pids) ::kill(pid, SIGINT);
    ::usleep(20000);
    EXPECT_EQ(w.evaluate({{0.2, 0.8}, {0.3, 0.3}}).size(), 2u);
  }
  for (int pid : pids) EXPECT_NE(::kill(pid, 0), 0) << "worker " << pid << " outlived its evaluator";
}

TEST(OptimEvaluator, TwoEvaluatorsDoNotKeepEachOthersWorkersAlive) {
  const Problem p = sphere(2);
  auto a = std::make_unique<ProcessEvaluator>(p, 2);
  ProcessEvaluator b(p, 2);  // forked while a's sockets were open
  const auto pids = a->worker_pids();
  a.reset();  // would hang here if b's workers held a's sockets
  for (int pid : pids) EXPECT_NE(::kill(pid, 0), 0);
  EXPECT_EQ(b.evaluate({{0.5, 0.5}}).size(), 1u);
}

TEST(OptimEvaluator, WrongDimensionIsRefused) {
  SerialEvaluator s(sphere(3));
  EXPECT_NE(message_of([&] {
              s.evaluate({{0.1, 0.2}});
            }).find("has 2 genes, the problem has 3"),
            std::string::npos);
}
