#pragma once
/// The optimisers selectable by name (docs/optimisers.md): the seed's steady-state GA (`ga`, and `ga-phase`,
/// the same GA for the phase-difference encoding), local random search (`random`), Boltzmann annealing
/// (`sa`), pagmo's CMA-ES (`cmaes`) and further pagmo algorithms as `pagmo:<name>`.
#include <cstdint>
#include <string>
#include <vector>

namespace modloco::optim {

/// one option of an algorithm, as passed in Settings::options (`key=value`)
struct OptionInfo {
  std::string key;            ///< e.g. "population"
  std::string default_value;  ///< as text, e.g. "100"
  std::string doc;            ///< one line, with the allowed range
};

struct AlgorithmInfo {
  std::string name;                 ///< the name to select it by, e.g. "ga", "pagmo:de"
  std::string summary;              ///< one line
  bool batched;                     ///< true: a step's candidates are evaluated as one batch (worth --jobs)
  std::vector<OptionInfo> options;  ///< every option it accepts
};

/// every algorithm, in the order they are documented
const std::vector<AlgorithmInfo>& algorithms();

/// seed §4.3 Boltzmann schedule: T(k) = t0 / ln k, for k >= 2 (throws std::invalid_argument otherwise)
double boltzmann_temperature(double t0, std::uint64_t k);

/// seed §4.3 acceptance probability of a move that changes the minimised energy by `delta_e` at temperature
/// `t`: h = 1 / (1 + exp(delta_e / t)); 1/2 for no change, above 1/2 for an improvement. Never NaN for t > 0.
double boltzmann_acceptance(double delta_e, double t);

}  // namespace modloco::optim
