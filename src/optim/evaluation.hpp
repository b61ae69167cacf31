#pragma once
// Checks shared by every evaluator, so serial, forked and (later) MPI evaluation refuse the same things.
#include <cstddef>

#include "modloco/optim/problem.hpp"

namespace modloco::optim::detail {

/// fill in the default cost and refuse a non-finite fitness or cost; `index` of `count` names the candidate
void finish_evaluation(const Problem& p, std::size_t index, std::size_t count, Evaluation& e);

/// "candidate 3 of 70" for messages
std::string candidate_name(std::size_t index, std::size_t count);

}  // namespace modloco::optim::detail
