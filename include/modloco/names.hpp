#pragma once
/// Near names, for "did you mean ...?" answers to a misspelt key, option or command.
#include <cstddef>
#include <string_view>

namespace modloco {

/// edits (insertions, deletions, substitutions) that turn `a` into `b`
std::size_t edit_distance(std::string_view a, std::string_view b);

}  // namespace modloco
