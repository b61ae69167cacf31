// The figures' scripts, run through gnuplot: what each panel's axes span compared with its data.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "io/gnuplot_ranges.hpp"
#include "modloco/experiments.hpp"
#include "modloco/files.hpp"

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
