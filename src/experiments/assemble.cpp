// An assembly run and its result files (shared by modloco assemble and the demo's first stage).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

#include "modloco/config.hpp"
#include "modloco/csv.hpp"
#include "modloco/experiments.hpp"
#include "modloco/files.hpp"
#include "modloco/model.hpp"
#include "modloco/plot.hpp"
#include "modloco/results.hpp"
#include "modloco/version.hpp"
#include "modloco/world_file.hpp"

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
  write_file_atomic(dir / "world.json", world_to_text(world.state(), config_hash(s)));
  // figures last: a figure that cannot be written (a full disk) is an error, after the results are safe
  return !plot || plot_with_gnuplot(dir, "metrics", assembly_metrics_plot_script(), 800, 900);
}

namespace {

// the world to continue, refused before anything is written when it cannot continue under `s`
std::unique_ptr<World> continued_world(const Scenario& s, const std::string& load, const NoteSink& note,
                                       double& start) {
  const WorldState st = load_world_file(load);
  if (const std::string why = start_target_problem(st, s); !why.empty()) throw WorldFileError(load, "modules", why);
  start = st.time;
  // a world's clock is its steps at the step that took them: continued at another step (another world.step,
  // or the fast model's own) it would start from another time, or not run at all
  const double step = effective_step(s.world);
  if (std::abs(static_cast<double>(st.steps) * step - st.time) > 1e-9 * std::max(1.0, st.time)) {
    std::ostringstream why;  // streamed, so the numbers read as they always did
    why << st.steps << " steps of " << step << " s are not its time " << st.time
        << " s: it was made with another time step or physics model (world.step, world.fast_step, world.model); "
           "continue it with the settings that made it";
    throw WorldFileError(load, "steps", why.str());
  }
  const std::string hash = world_config_hash(read_file(load));
  if (!hash.empty() && hash != config_hash(s) && note)
    note(load + " was made with config " + hash + ", continuing with " + config_hash(s));
  auto world = std::make_unique<World>(s, st);
  if (const std::string why = start_overlap_problem(*world); !why.empty())
    throw WorldFileError(load, "modules", why);
  return world;
}

}  // namespace

AssembleResult assemble(const AssembleSettings& settings, const std::function<void(const AssembleProgress&)>& progress,
                        const NoteSink& note) {
  const Scenario& s = settings.scenario;
  std::unique_ptr<World> world;
  double until = s.assembly.time;
  if (!settings.load.empty()) {
    double start = 0;
    world = continued_world(s, settings.load, note, start);
    until = start + s.assembly.time;  // the time is the extra duration when continuing
  } else {
    world = make_assembly_world(s);
  }
  prepare_output_dir(settings.out);
  std::optional<Recorder> rec;
  if (settings.record) {
    rec.emplace(*settings.record, std::string("modloco ") + version(), config_hash(s));
    rec->begin(*world, "assembly");
  }
  AssembleResult result;
  result.run = run_assembly(
      *world, until,
      [&](double f) {
        if (progress) progress({f, world->time(), until, world->docks().size()});
      },
      rec ? rec->observer() : std::function<void(const World&)>{});
  if (rec) rec->end(*world);
  // canonicalises: a world continued from world.json takes the very same steps as this one would have
  result.plotted = write_assembly_files(settings.out, s, *world, result.run, settings.plot);
  if (rec) write_file_atomic(settings.out / "trajectory.mlt", rec->encode());
  result.modules = world->module_count();
  result.time = world->time();
  result.recorded = rec.has_value();
  return result;
}

}  // namespace modloco
