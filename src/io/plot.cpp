// gnuplot is a program, not a library: scripts go next to the data so a user can edit and rerun them.
#include "modloco/plot.hpp"

#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <system_error>
#include <tuple>

#include "modloco/files.hpp"

namespace modloco {

namespace {
std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

/// the script for both terminals, writing to `png` and `svg`
std::string two_terminal_script(const std::string& name, const std::string& body, int w, int h,
                                const std::string& png, const std::string& svg) {
  std::ostringstream gp;
  gp << "# made by modloco; run `gnuplot " << name << ".gp` in this folder to remake " << name << ".png/.svg\n"
     << "set terminal pngcairo size " << w << "," << h << " noenhanced font 'Sans,10'\n"
     << "set output '" << png << "'\n"
     << body << "\n";
  // multiplot scripts cannot be replotted: run the body again for SVG instead
  const bool multiplot = body.find("multiplot") != std::string::npos;
  if (multiplot) gp << "unset multiplot\n";
  gp << "set terminal svg size " << w << "," << h << " noenhanced font 'Sans,10'\n"
     << "set output '" << svg << "'\n";
  if (multiplot)
    gp << body << "\nunset multiplot\n";
  else
    gp << "replot\n";
  return gp.str();
}

bool ends_with(const std::string& s, std::string_view tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}
}  // namespace

bool figure_complete(const std::string& bytes, FigureFormat format) {
  if (format == FigureFormat::png) {
    // the PNG signature, and the IEND chunk (zero length, type, fixed CRC) as the file's last 12 bytes
    static constexpr std::string_view signature("\x89PNG\r\n\x1a\n", 8);
    static constexpr std::string_view iend("\0\0\0\0IEND\xae\x42\x60\x82", 12);
    return bytes.compare(0, signature.size(), signature) == 0 && ends_with(bytes, iend);
  }
  std::size_t end = bytes.size();
  while (end > 0 && (bytes[end - 1] == '\n' || bytes[end - 1] == ' ' || bytes[end - 1] == '\r')) --end;
  return ends_with(bytes.substr(0, end), "</svg>");
}

bool plot_with_gnuplot(const std::filesystem::path& dir, const std::string& name, const std::string& script_body,
                       int width_px, int height_px) {
  namespace fs = std::filesystem;
  write_file_atomic(dir / (name + ".gp"), two_terminal_script(name, script_body, width_px, height_px,
                                                              name + ".png", name + ".svg"));
  // gnuplot draws into hidden part files, from a hidden copy of the script that names them: a figure replaces the
  // old one only once it is whole, and gnuplot's exit status says nothing about a full disk (it exits 0 with a cut
  // PNG and an empty SVG), so each part is checked before it is moved into place
  const std::string png_part = "." + name + ".png.part", svg_part = "." + name + ".svg.part";
  const std::string run_script = "." + name + ".gp.run";
  const auto remove_parts = [&] {
    std::error_code ec;
    fs::remove(dir / png_part, ec);
    fs::remove(dir / svg_part, ec);
    fs::remove(dir / run_script, ec);
  };
  write_file_atomic(dir / run_script,
                    two_terminal_script(name, script_body, width_px, height_px, png_part, svg_part));
  const std::string cmd = "cd " + shell_quote(dir.string()) + " && gnuplot " + shell_quote(run_script) +
                          " >/dev/null 2>" + shell_quote(name + ".gp.log");
  if (std::system(cmd.c_str()) != 0) {  // gnuplot missing or the script refused: the .gp and its log stay
    remove_parts();
    return false;
  }
  std::error_code ec;
  fs::remove(dir / (name + ".gp.log"), ec);
  for (const auto& [part, format, final_name] :
       {std::tuple{png_part, FigureFormat::png, name + ".png"}, std::tuple{svg_part, FigureFormat::svg,
                                                                             name + ".svg"}}) {
    std::string bytes;
    try {
      bytes = read_file(dir / part);
    } catch (const std::runtime_error&) {
      bytes.clear();
    }
    if (!figure_complete(bytes, format)) {
      remove_parts();
      throw std::runtime_error((dir / final_name).string() +
                               ": cannot write figure: gnuplot's output came out incomplete (is the disk full?)");
    }
    write_file_atomic(dir / final_name, bytes);
  }
  remove_parts();
  return true;
}

}  // namespace modloco
