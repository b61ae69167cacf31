// gnuplot is a program, not a library: scripts go next to the data so a user can edit and rerun them.
#include "modloco/plot.hpp"

#include <cstdlib>
#include <sstream>

#include "modloco/files.hpp"

namespace modloco {

namespace {
std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}
}  // namespace

bool plot_with_gnuplot(const std::filesystem::path& dir, const std::string& name, const std::string& script_body,
                       int width_px, int height_px) {
  std::ostringstream gp;
  gp << "# made by modloco; run `gnuplot " << name << ".gp` in this folder to remake " << name << ".png/.svg\n"
     << "set terminal pngcairo size " << width_px << "," << height_px << " noenhanced font 'Sans,10'\n"
     << "set output '" << name << ".png'\n"
     << script_body << "\n"
     << "set terminal svg size " << width_px << "," << height_px << " noenhanced font 'Sans,10'\n"
     << "set output '" << name << ".svg'\n"
     << "replot\n";
  // multiplot scripts cannot be replotted: run the body again for SVG instead
  std::string text = gp.str();
  if (script_body.find("multiplot") != std::string::npos) {
    std::ostringstream g2;
    g2 << "# made by modloco; run `gnuplot " << name << ".gp` in this folder to remake " << name << ".png/.svg\n"
       << "set terminal pngcairo size " << width_px << "," << height_px << " noenhanced font 'Sans,10'\n"
       << "set output '" << name << ".png'\n"
       << script_body << "\nunset multiplot\n"
       << "set terminal svg size " << width_px << "," << height_px << " noenhanced font 'Sans,10'\n"
       << "set output '" << name << ".svg'\n"
       << script_body << "\nunset multiplot\n";
    text = g2.str();
  }
  write_file_atomic(dir / (name + ".gp"), text);
  const std::string cmd = "cd " + shell_quote(dir.string()) + " && gnuplot " + shell_quote(name + ".gp") +
                          " >/dev/null 2>" + shell_quote(name + ".gp.log");
  const int rc = std::system(cmd.c_str());
  if (rc == 0) std::filesystem::remove(dir / (name + ".gp.log"));
  return rc == 0;
}

}  // namespace modloco
