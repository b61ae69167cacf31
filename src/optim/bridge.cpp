// The ledger every evaluation of a run goes through, and the pagmo problem that forwards to it.
#include "optim/bridge.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>
#include <stdexcept>

namespace modloco::optim::detail {

namespace {
bool same_bits(const Genes& a, const Genes& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}
}  // namespace

void Ledger::begin_step(Mode m) {
  cache_.clear();
  recorded_.clear();
  mode_ = m;
}

void Ledger::end_step() {
  for (const auto& e : cache_)
    if (!e.used) ++unused_prefetch_;
  cache_.clear();
  recorded_.clear();
  mode_ = Mode::direct;
}

Genes Ledger::clip(const Genes& x) const {
  if (x.size() != problem_.dimension())
    throw std::logic_error("optim: an algorithm proposed " + std::to_string(x.size()) +
                           " genes, the problem has " + std::to_string(problem_.dimension()));
  Genes y(x.size());
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (std::isnan(x[i]))
      throw std::logic_error("optim: an algorithm proposed NaN for gene " + std::to_string(i));
    y[i] = std::clamp(x[i], problem_.lower[i], problem_.upper[i]);
  }
  return y;
}

Ledger::Entry* Ledger::find(const Genes& x) {
  for (auto& e : cache_)
    if (same_bits(e.x, x)) return &e;
  return nullptr;
}

void Ledger::count(Genes x, const Evaluation& e) {
  if (exact()) counted_.push_back({x, e});
  ++evaluations_;
  sim_seconds_ += e.sim_seconds;
  if (!best_.valid || e.fitness > best_.eval.fitness) {
    best_.valid = true;
    best_.genes = x;
    best_.eval = e;
    best_.at_evaluation = evaluations_;
    best_.at_seconds = sim_seconds_;
  }
  cache_.push_back({std::move(x), e.fitness, false});
}

// The batch's candidates are counted in order while the budget lasts, so which of them count depends only on their
// results, never on how many workers evaluated them or in what chunks. Answers come from the journal first (a
// replayed step); the rest are evaluated whole while the budget is far (always, under the budget stop "step",
// whose budget here is infinite: one batch, as before the rule existed), in chunks of the evaluator's width near
// its end, so that little is simulated past it. Under "exact" every result is journalled before it is counted:
// when the budget runs out the step's work is kept for the resume that replays the step.
void Ledger::evaluate_counted(std::vector<Genes>& batch, double bar) {
  std::vector<std::optional<Evaluation>> res(batch.size());
  for (std::size_t i = 0; i < batch.size(); ++i)
    for (const Done& d : journal_)
      if (same_bits(d.x, batch[i])) {
        res[i] = d.eval;
        break;
      }
  std::size_t next = 0;
  while (next < batch.size()) {
    for (; next < batch.size() && res[next]; ++next) {
      if (sim_seconds_ >= budget_) throw BudgetSpent{};
      count(batch[next], *res[next]);
    }
    if (next == batch.size()) break;
    if (sim_seconds_ >= budget_) throw BudgetSpent{};
    std::vector<std::size_t> todo;
    for (std::size_t i = next; i < batch.size(); ++i)
      if (!res[i]) todo.push_back(i);
    // far from the end (every candidate at three times its nominal cost still fits): all at once
    const bool far = sim_seconds_ + 3.0 * problem_.sim_seconds * static_cast<double>(todo.size()) < budget_;
    if (!far) todo.resize(std::min<std::size_t>(todo.size(), std::max(1u, evaluator_.concurrency())));
    std::vector<Genes> chunk;
    for (std::size_t i : todo) chunk.push_back(batch[i]);
    std::vector<Evaluation> got = evaluator_.evaluate(chunk, bar);
    if (got.size() != chunk.size())
      throw std::runtime_error("optim: the evaluator returned " + std::to_string(got.size()) + " results for " +
                               std::to_string(chunk.size()) + " candidates");
    for (std::size_t k = 0; k < todo.size(); ++k) {
      if (exact()) journal_.push_back({chunk[k], got[k]});
      res[todo[k]] = std::move(got[k]);
    }
  }
}

std::vector<double> Ledger::evaluate(const std::vector<Genes>& xs) {
  std::vector<Genes> clipped;
  clipped.reserve(xs.size());
  for (const auto& x : xs) clipped.push_back(clip(x));
  // the batch: candidates not answered yet, each once, in order of first appearance
  std::vector<Genes> batch;
  for (const auto& x : clipped) {
    if (find(x)) continue;
    bool dup = false;
    for (const auto& b : batch)
      if (same_bits(b, x)) {
        dup = true;
        break;
      }
    if (!dup) batch.push_back(x);
  }
  if (!batch.empty()) {
    // the best before the batch, the same however many workers share it (fitness_given_best)
    evaluate_counted(batch, best_.valid ? best_.eval.fitness : kNoBest);
  }
  std::vector<double> out;
  out.reserve(clipped.size());
  for (const auto& x : clipped) {
    Entry* e = find(x);
    e->used = true;
    out.push_back(e->fitness);
  }
  return out;
}

pagmo::vector_double Ledger::minimised(const std::vector<Genes>& xs) {
  if (mode_ == Mode::record) {
    for (const auto& x : xs) recorded_.push_back(clip(x));
    return pagmo::vector_double(xs.size(), 0.0);
  }
  std::vector<double> f = evaluate(xs);
  for (double& v : f) v = -v;
  return f;
}

void Ledger::evaluate_recorded() {
  std::vector<Genes> rec = std::move(recorded_);
  recorded_.clear();
  if (rec.empty()) return;
  evaluate(rec);
  // answers count as used only when the real pass asks for them
  for (auto& e : cache_) e.used = false;
}

Ledger& PagmoProblem::ledger() const {
  if (!ledger_) throw std::logic_error("optim: the pagmo problem has no ledger attached");
  return *ledger_;
}

pagmo::vector_double PagmoProblem::fitness(const pagmo::vector_double& x) const {
  return ledger().minimised({x});
}

pagmo::vector_double PagmoProblem::batch_fitness(const pagmo::vector_double& dvs) const {
  const std::size_t d = lo_.size();
  if (d == 0 || dvs.size() % d != 0)
    throw std::invalid_argument("optim: a batch of " + std::to_string(dvs.size()) +
                                " values is not a whole number of " + std::to_string(d) + "-gene candidates");
  std::vector<Genes> xs(dvs.size() / d);
  for (std::size_t i = 0; i < xs.size(); ++i)
    xs[i].assign(dvs.begin() + static_cast<std::ptrdiff_t>(i * d),
                 dvs.begin() + static_cast<std::ptrdiff_t>((i + 1) * d));
  return ledger().minimised(xs);
}

}  // namespace modloco::optim::detail

PAGMO_S11N_PROBLEM_IMPLEMENT(modloco::optim::detail::PagmoProblem)
