#pragma once
/// The gait-learning problem of seed ch. 4 as an optimisation problem: an assembled group, an encoding and a
/// scenario make a Problem whose fitness is the honest distance of docs/locomotion.md. Shared by `modloco
/// optimise` (in one process, in forked workers or on MPI ranks) and by sweeps of `optimise`, so every route
/// builds the very same problem from the same inputs.
#include <filesystem>
#include <string>
#include <string_view>

#include "modloco/locomotion.hpp"
#include "modloco/optim/problem.hpp"
#include "modloco/params.hpp"
#include "modloco/world.hpp"

namespace modloco::optim {

/// the group in a world file's text: a stood group as `modloco group` writes it, or the largest group of any
/// world file, stood on the ground. Throws ConfigError (no module, not a tree) or WorldFileError naming
/// `source`.
WorldState gait_group_from_text(std::string_view text, const std::string& source, const Scenario& s);
/// the same from a file (WorldFileError when it cannot be read)
WorldState load_gait_group(const std::filesystem::path& file, const Scenario& s);

/// the encoding an algorithm works on by default (seed: GA on Eq 3.5 couplings, GA-phase on phase
/// differences, random search and annealing on harmonic oscillators)
Encoding default_encoding(const std::string& algo);

/// "gait/<encoding>/<modules>": the problem's name (checked on resume); "gait/phase-tree/4" and
/// "gait/phase-per_oscillator/4" for the phase encoding's other layouts (locomotion.phase_genome)
std::string gait_problem_name(const WorldState& group, Encoding e, PhaseGenome layout = PhaseGenome::seed);

/// the problem: genes in [0, 1], one block per module, the nominal simulated cost of one evaluation
Problem gait_problem(const Scenario& s, const WorldState& group, Encoding e);

/// everything a worker process or rank needs to build the same problem without reading any file: the
/// scenario as TOML with its config hash, the group file's text and the encoding, as one JSON string
std::string gait_context(const Scenario& s, const std::string& group_text, const std::string& group_source,
                         Encoding e);
/// the problem of a gait_context(); throws std::runtime_error when it is damaged or the scenario does not
/// read back to the same config hash
Problem gait_problem_from_context(const std::string& context);

}  // namespace modloco::optim
