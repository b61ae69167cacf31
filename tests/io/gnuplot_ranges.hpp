#pragma once
// Runs a figure's gnuplot script with no output and reads back, per panel, how far its axes and its data reach.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "modloco/files.hpp"

namespace plot_test {

namespace fs = std::filesystem;

struct Ranges {
  double x_max, y_min, y_max, data_x_max, data_y_min, data_y_max;
};

// runs `body` in `dir` with no output, printing after every `plot` line the axes' and the data's extremes
inline std::vector<Ranges> panel_ranges(const fs::path& dir, const std::string& body) {
  std::ostringstream gp;
  gp << "set terminal unknown\nset print 'ranges.txt'\n";
  std::istringstream lines(body);
  bool plotting = false;  // inside a plot command, which may go on over lines ending in a backslash
  for (std::string line; std::getline(lines, line);) {
    gp << line << "\n";
    plotting = plotting || line.rfind("plot ", 0) == 0;
    if (plotting && (line.empty() || line.back() != '\\')) {
      gp << "print GPVAL_X_MAX, GPVAL_Y_MIN, GPVAL_Y_MAX, GPVAL_DATA_X_MAX, GPVAL_DATA_Y_MIN, GPVAL_DATA_Y_MAX\n";
      plotting = false;
    }
  }
  modloco::write_file_atomic(dir / "ranges.gp", gp.str());
  const std::string cmd = "cd '" + dir.string() + "' && gnuplot ranges.gp > /dev/null 2>&1";
  if (WEXITSTATUS(std::system(cmd.c_str())) != 0) return {};
  std::vector<Ranges> out;
  std::ifstream in(dir / "ranges.txt");
  for (Ranges r{}; in >> r.x_max >> r.y_min >> r.y_max >> r.data_x_max >> r.data_y_min >> r.data_y_max;)
    out.push_back(r);
  return out;
}

inline bool have_gnuplot() {
  return WEXITSTATUS(std::system("gnuplot --version > /dev/null 2>&1")) == 0;
}

// the part of a script modloco wrote (plot_with_gnuplot) that draws the PNG, without its terminal and output
inline std::string png_body(const std::string& script) {
  std::istringstream in(script);
  std::string body;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("set terminal svg", 0) == 0) break;
    if (line.rfind("set terminal", 0) == 0 || line.rfind("set output", 0) == 0) continue;
    body += line + "\n";
  }
  return body;
}

}  // namespace plot_test
