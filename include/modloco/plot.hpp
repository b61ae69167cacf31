#pragma once
/// Plots through gnuplot (Debian's gnuplot-nox): each experiment writes a script and its PNG and SVG.
#include <filesystem>
#include <string>

namespace modloco {

/// write `script_body` as `<dir>/<name>.gp` with a PNG terminal, then again for SVG, and run gnuplot in `dir`
/// for both, producing `<name>.png` and `<name>.svg`. The body must not set the terminal or output. Returns
/// false (and leaves the .gp file for the user) when gnuplot is missing or fails; never throws for that.
bool plot_with_gnuplot(const std::filesystem::path& dir, const std::string& name, const std::string& script_body,
                       int width_px = 900, int height_px = 600);

}  // namespace modloco
