#pragma once
/// Result files of the assembly experiment (metrics.json), with their provenance.
#include <string>

#include "modloco/assembly.hpp"
#include "modloco/params.hpp"
#include "modloco/world.hpp"

namespace modloco {

/// metrics.json: final metrics, the time series, docks, explosion flag, seed, config hash, version, effective
/// config. Byte-identical for the same scenario and seed (no wall-clock times in it).
std::string assembly_metrics_json(const Scenario& s, const World& world, const AssemblyRun& run);

}  // namespace modloco
