// Problem validation and the in-process evaluator.
#include "modloco/optim/problem.hpp"

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>

#include "optim/evaluation.hpp"

namespace modloco::optim {

namespace {
std::string num(double v) {
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, end);
}
}  // namespace

void validate(const Problem& p) {
  const std::string where = "optim problem '" + p.name + "': ";
  if (p.lower.empty()) throw std::invalid_argument(where + "no genes (the bounds are empty)");
  if (p.lower.size() != p.upper.size())
    throw std::invalid_argument(where + "lower has " + std::to_string(p.lower.size()) +
                                " bounds but upper has " + std::to_string(p.upper.size()));
  for (std::size_t i = 0; i < p.lower.size(); ++i) {
    if (!std::isfinite(p.lower[i]) || !std::isfinite(p.upper[i]))
      throw std::invalid_argument(where + "bounds of gene " + std::to_string(i) + " must be finite, got [" +
                                  num(p.lower[i]) + ", " + num(p.upper[i]) + "]");
    if (p.lower[i] > p.upper[i])
      throw std::invalid_argument(where + "gene " + std::to_string(i) + " has lower " + num(p.lower[i]) +
                                  " > upper " + num(p.upper[i]));
  }
  if (!(p.sim_seconds > 0) || !std::isfinite(p.sim_seconds))
    throw std::invalid_argument(
        where + "sim_seconds (simulated cost of one evaluation) must be finite and > 0, got " +
        num(p.sim_seconds));
  if (!p.fitness) throw std::invalid_argument(where + "no fitness function");
  if (!p.blocks.empty()) {
    std::vector<int> seen(p.dimension(), -1);
    for (std::size_t b = 0; b < p.blocks.size(); ++b) {
      if (p.blocks[b].empty())
        throw std::invalid_argument(where + "block " + std::to_string(b) + " is empty");
      for (std::size_t g : p.blocks[b]) {
        if (g >= p.dimension())
          throw std::invalid_argument(where + "block " + std::to_string(b) + " names gene " +
                                      std::to_string(g) + " but there are only " +
                                      std::to_string(p.dimension()));
        if (seen[g] >= 0)
          throw std::invalid_argument(where + "gene " + std::to_string(g) + " is in block " +
                                      std::to_string(seen[g]) + " and in block " + std::to_string(b));
        seen[g] = static_cast<int>(b);
      }
    }
    for (std::size_t g = 0; g < seen.size(); ++g)
      if (seen[g] < 0) throw std::invalid_argument(where + "gene " + std::to_string(g) + " is in no block");
  }
}

namespace detail {

std::string candidate_name(std::size_t index, std::size_t count) {
  return "candidate " + std::to_string(index) + " of " + std::to_string(count);
}

void finish_evaluation(const Problem& p, std::size_t index, std::size_t count, Evaluation& e) {
  if (!std::isfinite(e.fitness))
    throw std::runtime_error("optim: the fitness of " + candidate_name(index, count) + " is " +
                             num(e.fitness) +
                             "; a fitness must be finite (score a failed run with a finite value such as 0)" +
                             (e.info.empty() ? std::string() : " [info: " + e.info + "]"));
  if (e.sim_seconds < 0) e.sim_seconds = p.sim_seconds;
  if (!std::isfinite(e.sim_seconds))
    throw std::runtime_error("optim: the simulated cost of " + candidate_name(index, count) + " is " +
                             num(e.sim_seconds) + "; it must be finite");
}

}  // namespace detail

SerialEvaluator::SerialEvaluator(Problem problem) : problem_(std::move(problem)) {
  validate(problem_);
}

Evaluation evaluate_candidate(const Problem& p, const Genes& x, double best) {
  return p.fitness_given_best ? p.fitness_given_best(x, best) : p.fitness(x);
}

std::vector<Evaluation> SerialEvaluator::evaluate(const std::vector<Genes>& candidates, double best) {
  std::vector<Evaluation> out;
  out.reserve(candidates.size());
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (candidates[i].size() != problem_.dimension())
      throw std::invalid_argument("optim: " + detail::candidate_name(i, candidates.size()) + " has " +
                                  std::to_string(candidates[i].size()) + " genes, the problem has " +
                                  std::to_string(problem_.dimension()));
    Evaluation e;
    try {
      e = evaluate_candidate(problem_, candidates[i], best);
    } catch (const std::exception& ex) {
      throw std::runtime_error("optim: evaluating " + detail::candidate_name(i, candidates.size()) +
                               " failed: " + ex.what());
    }
    detail::finish_evaluation(problem_, i, candidates.size(), e);
    out.push_back(std::move(e));
  }
  return out;
}

std::unique_ptr<BatchEvaluator> make_local_evaluator(Problem problem, unsigned jobs) {
  if (jobs == 0) throw std::invalid_argument("optim: jobs must be at least 1, got 0");
  if (jobs == 1) return std::make_unique<SerialEvaluator>(std::move(problem));
  return std::make_unique<ProcessEvaluator>(std::move(problem), jobs);
}

}  // namespace modloco::optim
