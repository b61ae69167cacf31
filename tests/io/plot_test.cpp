// The figures' scripts, run through gnuplot: what each panel's axes span compared with its data.
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <vector>

#include "io/gnuplot_ranges.hpp"
#include "modloco/experiments.hpp"
#include "modloco/files.hpp"
#include "modloco/plot.hpp"

namespace {
namespace fs = std::filesystem;
using namespace plot_test;
}  // namespace

// the last values of an assembly are extremes (fewest components, largest groups) and used to lie on the frame,
// where the border hid them
TEST(Figures, MetricsKeepTheirExtremesInsideTheFrame) {
  if (!have_gnuplot()) GTEST_SKIP() << "no gnuplot";
  const fs::path dir = fs::temp_directory_path() / ("modloco_plot_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ostringstream csv;
  csv << "time,components,mean_group_size,mean_connections_per_module,docks,largest_group\n";
  for (int t = 0; t <= 60; ++t) {
    const int docks = t < 18 ? 0 : t < 26 ? 1 : t < 38 ? 2 : 3;
    csv << t << "," << 10 - docks << "," << 10.0 / (10 - docks) << "," << 0.2 * docks << "," << docks << ","
        << 1 + (docks > 0) << "\n";
  }
  modloco::write_file_atomic(dir / "metrics.csv", csv.str());
  const auto panels = panel_ranges(dir, modloco::assembly_metrics_plot_script());
  ASSERT_EQ(panels.size(), 3u);
  for (const Ranges& r : panels) {
    EXPECT_LT(r.y_min, r.data_y_min);
    EXPECT_GT(r.y_max, r.data_y_max);
    EXPECT_GT(r.x_max, r.data_x_max) << "the last sample sits on the right border";
  }
  fs::remove_all(dir);
}

namespace {
// a folder with the data of a small assembly figure
fs::path metrics_folder(const fs::path& dir) {
  std::ostringstream csv;
  csv << "time,components,mean_group_size,mean_connections_per_module,docks,largest_group\n";
  for (int t = 0; t <= 60; ++t) csv << t << "," << 10 - t / 20 << ",1.2,0.3," << t / 20 << ",2\n";
  modloco::write_file_atomic(dir / "metrics.csv", csv.str());
  return dir;
}
std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
}  // namespace

TEST(Figures, CompletenessOfPngAndSvgIsRecognised) {
  if (!have_gnuplot()) GTEST_SKIP() << "no gnuplot";
  const fs::path dir = fs::temp_directory_path() / ("modloco_plot_whole_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  ASSERT_TRUE(modloco::plot_with_gnuplot(metrics_folder(dir), "metrics", modloco::assembly_metrics_plot_script()));
  const std::string png = slurp(dir / "metrics.png"), svg = slurp(dir / "metrics.svg");
  EXPECT_TRUE(modloco::figure_complete(png, modloco::FigureFormat::png));
  EXPECT_TRUE(modloco::figure_complete(svg, modloco::FigureFormat::svg));
  // what a full disk leaves: the first 4 KiB of each
  EXPECT_FALSE(modloco::figure_complete(png.substr(0, 4096), modloco::FigureFormat::png));
  EXPECT_FALSE(modloco::figure_complete(svg.substr(0, 4096), modloco::FigureFormat::svg));
  EXPECT_FALSE(modloco::figure_complete("", modloco::FigureFormat::svg));
  // nothing of the run's hidden files is left behind
  for (const auto& e : fs::directory_iterator(dir)) EXPECT_NE(e.path().filename().string()[0], '.') << e.path();
  fs::remove_all(dir);
}

// issue 22 item 11: on a full file system gnuplot exits 0 with a cut PNG and an empty SVG, and the figure used to
// be reported as made. A 48 KiB tmpfs holds the data and the script but not the figures.
TEST(Figures, AFullDiskIsAnErrorAndKeepsTheOldFigure) {
  if (!have_gnuplot()) GTEST_SKIP() << "no gnuplot";
  const fs::path dir = fs::temp_directory_path() / ("modloco_plot_full_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  if (::mount("tmpfs", dir.c_str(), "tmpfs", 0, "size=48k") != 0)
    GTEST_SKIP() << "cannot mount a small tmpfs here (needs root): " << std::strerror(errno);
  struct Unmount {
    fs::path d;
    ~Unmount() {
      ::umount(d.c_str());
      fs::remove_all(d);
    }
  } unmount{dir};
  metrics_folder(dir);
  modloco::write_file_atomic(dir / "metrics.png", "the figure of an earlier run");
  try {
    modloco::plot_with_gnuplot(dir, "metrics", modloco::assembly_metrics_plot_script());
    ADD_FAILURE() << "a figure cut short by the full disk was reported as made";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("metrics.png"), std::string::npos) << e.what();
  }
  EXPECT_EQ(slurp(dir / "metrics.png"), "the figure of an earlier run");
  EXPECT_FALSE(fs::exists(dir / "metrics.svg"));
}
