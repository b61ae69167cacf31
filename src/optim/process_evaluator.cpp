// Evaluation in local worker processes (modloco/parallel.hpp's ProcessPool): a candidate travels as its genes'
// raw doubles (followed by the batch's best fitness when the problem has fitness_given_best), an evaluation comes
// back as the fitness and cost as raw doubles followed by the info text, so a value computed in a worker is the
// very double a serial evaluation gives.
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>

#include "modloco/optim/problem.hpp"
#include "modloco/parallel.hpp"
#include "optim/evaluation.hpp"

namespace modloco::optim {

namespace {

std::string evaluate_request(const Problem& problem, const std::string& request) {
  Genes x(request.size() / sizeof(double));
  if (!x.empty()) std::memcpy(x.data(), request.data(), x.size() * sizeof(double));
  double best = kNoBest;
  if (problem.fitness_given_best && !x.empty()) {
    best = x.back();
    x.pop_back();
  }
  const Evaluation e = evaluate_candidate(problem, x, best);
  std::string reply(2 * sizeof(double), '\0');
  std::memcpy(reply.data(), &e.fitness, sizeof(double));
  std::memcpy(reply.data() + sizeof(double), &e.sim_seconds, sizeof(double));
  return reply + e.info;
}

}  // namespace

struct ProcessEvaluator::Impl {
  Problem problem;
  std::optional<ProcessPool> pool;
};

ProcessEvaluator::ProcessEvaluator(Problem problem, unsigned jobs) : impl_(std::make_unique<Impl>()) {
  validate(problem);
  if (jobs == 0) throw std::invalid_argument("optim: jobs must be at least 1, got 0");
  impl_->problem = std::move(problem);
  const Problem& p = impl_->problem;
  impl_->pool.emplace([&p](const std::string& request) { return evaluate_request(p, request); }, jobs, "optim",
                      "evaluating", "candidate");
}

ProcessEvaluator::~ProcessEvaluator() = default;

unsigned ProcessEvaluator::concurrency() const {
  return impl_->pool->size();
}

std::vector<int> ProcessEvaluator::worker_pids() const {
  return impl_->pool->pids();
}

std::vector<Evaluation> ProcessEvaluator::evaluate(const std::vector<Genes>& candidates, double best) {
  Impl& m = *impl_;
  if (m.pool->broken())
    throw std::runtime_error("optim: this process evaluator lost a worker and cannot be used again");
  const std::size_t n = candidates.size();
  std::vector<std::string> requests(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (candidates[i].size() != m.problem.dimension())
      throw std::invalid_argument("optim: " + detail::candidate_name(i, n) + " has " +
                                  std::to_string(candidates[i].size()) + " genes, the problem has " +
                                  std::to_string(m.problem.dimension()));
    requests[i].assign(reinterpret_cast<const char*>(candidates[i].data()), candidates[i].size() * sizeof(double));
    if (m.problem.fitness_given_best) requests[i].append(reinterpret_cast<const char*>(&best), sizeof best);
  }
  std::vector<Evaluation> out(n);
  const std::string error = m.pool->run(
      requests,
      [&](std::size_t i, std::string& reply) -> std::string {
        Evaluation e;
        if (reply.size() < 2 * sizeof(double))
          return "optim: a worker's reply for " + detail::candidate_name(i, n) + " is cut short";
        std::memcpy(&e.fitness, reply.data(), sizeof(double));
        std::memcpy(&e.sim_seconds, reply.data() + sizeof(double), sizeof(double));
        e.info = reply.substr(2 * sizeof(double));
        try {
          detail::finish_evaluation(m.problem, i, n, e);
        } catch (const std::exception& ex) {
          return ex.what();
        }
        out[i] = std::move(e);
        return {};
      },
      [n](std::size_t i) { return detail::candidate_name(i, n); });
  if (!error.empty()) throw std::runtime_error(error);
  return out;
}

}  // namespace modloco::optim
