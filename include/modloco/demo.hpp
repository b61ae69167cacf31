#pragma once
/// Pieces of the experiment commands that the one-command demo (`modloco demo`, docs/demo.md) runs as its
/// stages, so that the demo and `modloco assemble` write their files the same way.
#include <filesystem>
#include <string>

#include "modloco/assembly.hpp"
#include "modloco/params.hpp"
#include "modloco/world.hpp"

namespace modloco {

/// metrics.csv of an assembly run: a header, then one row per sample
std::string assembly_metrics_csv(const AssemblyRun& run);

/// the gnuplot body of metrics.png/.svg (components, mean group size, connections per module over time)
std::string assembly_metrics_plot_script();

/// the result files of an assembly in `dir`: metrics.json, metrics.csv, with `plot` metrics.png/.svg/.gp, and
/// world.json last (so that its presence says the others are complete). Canonicalises the world first, so
/// that
/// `--load world.json` continues with the very same bits. Returns false when gnuplot failed (the .gp is
/// left).
bool write_assembly_files(const std::filesystem::path& dir, const Scenario& s, World& world,
                          const AssemblyRun& run, bool plot);

/// refuse an optimisation algorithm name or option set before any simulation: throws std::invalid_argument
/// with the driver's message (unknown name, unknown option, bad value). Checked on a free problem of
/// `dimension` genes.
void check_algorithm(const std::string& algo, std::size_t dimension);

}  // namespace modloco
