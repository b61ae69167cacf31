// The assembly's result files, shared by modloco assemble and modloco demo, and an early check of an
// algorithm.
#include "modloco/demo.hpp"

#include <cstdio>
#include <string>

#include "modloco/config.hpp"
#include "modloco/csv.hpp"
#include "modloco/files.hpp"
#include "modloco/plot.hpp"
#include "modloco/results.hpp"
#include "modloco/world_file.hpp"
#include "optim/registry.hpp"

namespace modloco {

std::string assembly_metrics_csv(const AssemblyRun& run) {
  std::string csv =
      csv_row({"time", "components", "mean_group_size", "mean_connections_per_module", "docks", "largest_group"});
  auto printed = [](const char* format, double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, format, v);
    return std::string(buf);
  };
  for (const auto& smp : run.series)
    csv += csv_row({printed("%.3f", smp.time), std::to_string(smp.metrics.components),
                    printed("%.6g", smp.metrics.mean_group_size),
                    printed("%.6g", smp.metrics.mean_connections_per_module), std::to_string(smp.metrics.docks),
                    std::to_string(smp.metrics.largest_group)});
  return csv;
}

std::string assembly_metrics_plot_script() {
  // the offsets pad each range: the last values are usually an extreme of the curve and would lie on the border;
  // steps, since a sampled value holds until the next sample
  return "set datafile separator ','\nset key autotitle columnhead\nset multiplot layout 3,1 title "
         "'assembly'\n"
         "set grid\nset autoscale xfixmax\nset offsets 0, graph 0.02, graph 0.08, graph 0.08\n"
         "set xlabel 'time (s)'\nset ylabel 'components'\nplot 'metrics.csv' using 1:2 with steps lw 1.5 notitle\n"
         "set ylabel 'mean group size'\nplot 'metrics.csv' using 1:3 with steps lw 1.5 notitle\n"
         "set ylabel 'connections per module'\nplot 'metrics.csv' using 1:4 with steps lw 1.5 notitle\n";
}

bool write_assembly_files(const std::filesystem::path& dir, const Scenario& s, World& world,
                          const AssemblyRun& run, bool plot) {
  world.canonicalise();
  write_file_atomic(dir / "metrics.json", assembly_metrics_json(s, world, run));
  write_file_atomic(dir / "metrics.csv", assembly_metrics_csv(run));
  const bool plotted = !plot || plot_with_gnuplot(dir, "metrics", assembly_metrics_plot_script(), 800, 900);
  write_file_atomic(dir / "world.json", world_to_text(world.state(), config_hash(s)));
  return plotted;
}

void check_algorithm(const std::string& algo, std::size_t dimension) {
  optim::Problem p;
  p.name = "check";
  p.lower.assign(dimension, 0.0);
  p.upper.assign(dimension, 1.0);
  p.sim_seconds = 1;
  p.fitness = [](const optim::Genes&) { return optim::Evaluation{0, "", 1}; };
  optim::detail::build_algorithm(algo, {}, 1, p);
}

}  // namespace modloco
