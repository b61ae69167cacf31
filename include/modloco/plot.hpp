#pragma once
/// Plots through gnuplot (Debian's gnuplot-nox): each experiment writes a script and its PNG and SVG.
#include <filesystem>
#include <string>

namespace modloco {

/// write `script_body` as `<dir>/<name>.gp` with a PNG terminal, then again for SVG, and run gnuplot in `dir`
/// for both, producing `<name>.png` and `<name>.svg`. The body must not set the terminal or output. Returns
/// false (and leaves the .gp file and gnuplot's messages in `<name>.gp.log` for the user) when gnuplot is missing
/// or refuses the script. A figure that gnuplot wrote incompletely (a full disk) throws std::runtime_error naming
/// it, and the old figure of that name, if any, is left as it was: figures are put in place whole, like every
/// other result file.
enum class FigureFormat { png, svg };

/// whether `bytes` are a whole figure: a PNG from its signature to its IEND chunk, an SVG up to its closing tag
bool figure_complete(const std::string& bytes, FigureFormat format);

bool plot_with_gnuplot(const std::filesystem::path& dir, const std::string& name, const std::string& script_body,
                       int width_px = 900, int height_px = 600);

}  // namespace modloco
