// modloco assemble: modules wander in the arena and dock; writes world.json and metrics.json.
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "modloco/config.hpp"
#include "modloco/experiments.hpp"

namespace modloco::cli {

namespace {
struct AssembleOptions {
  ScenarioFlags flags;
  std::string out;
  std::string load;
  // kept as text and set through the parameter table, so range errors name the key
  std::string modules, time, seed, dmax, lmax, delta_max;
  bool no_plot = false;
  bool record = false;
  double record_fps = RecordSettings{}.fps;
};

int run(const AssembleOptions& o) {
  AssembleSettings settings;
  settings.scenario = o.flags.build([&](Scenario& sc) {
    const std::pair<const std::string*, const char*> flags[] = {
        {&o.modules, "assembly.modules"}, {&o.time, "assembly.time"},  {&o.seed, "assembly.seed"},
        {&o.dmax, "dock.d_max_cm"},       {&o.lmax, "dock.l_max_cm"}, {&o.delta_max, "dock.delta_max_deg"}};
    for (const auto& [value, key] : flags)
      if (!value->empty()) set_param(sc, key, *value, "command line");
  });
  settings.out = o.out;
  settings.load = o.load;
  settings.plot = !o.no_plot;
  if (o.record) settings.record = RecordSettings{.fps = o.record_fps};
  Progress progress("assemble");
  const AssembleResult r = assemble(
      settings,
      [&](const AssembleProgress& p) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "t=%.0f/%.0f s  docks=%zu", p.time, p.until, p.docks);
        progress.update(p.fraction, buf);
      },
      [](const std::string& text) { std::cerr << "modloco: note: " << text << "\n"; });
  progress.done();
  if (!r.plotted) std::cerr << "modloco: note: gnuplot failed; metrics.gp left in " << o.out << "\n";
  const AssemblyMetrics& m = r.run.final_metrics;
  std::printf("%d modules, %.1f s simulated: %d docks, %d components, mean group size %.2f, "
              "%.2f connections per module, largest group %d%s\n",
              r.modules, r.time, m.docks, m.components, m.mean_group_size, m.mean_connections_per_module,
              m.largest_group, r.run.exploded ? " [EXPLODED]" : "");
  if (r.run.exploded) std::printf("exploded: %s\n", r.run.explosion.c_str());
  std::printf("wrote %s/world.json, metrics.json, metrics.csv%s\n", o.out.c_str(), r.recorded ? ", trajectory.mlt" : "");
  return r.run.exploded ? kExitFailed : kExitOk;
}
}  // namespace

void add_assemble_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<AssembleOptions>();
  auto* cmd = app.add_subcommand("assemble", "modules wander in a circular arena and dock (seed ch. 2)");
  o->flags.add_to(cmd);
  cmd->add_option("--out", o->out, "output folder")->required();
  cmd->add_option("--modules", o->modules, "number of modules (assembly.modules)");
  cmd->add_option("--time", o->time, "simulated seconds (assembly.time); with --load, seconds to add");
  cmd->add_option("--seed", o->seed, "experiment seed (assembly.seed)");
  cmd->add_option("--dmax", o->dmax, "d_max in cm (dock.d_max_cm)");
  cmd->add_option("--lmax", o->lmax, "l_max in cm (dock.l_max_cm)");
  cmd->add_option("--delta-max", o->delta_max, "delta_max in degrees (dock.delta_max_deg)");
  cmd->add_option("--load", o->load, "continue from a world file");
  cmd->add_flag("--no-plot", o->no_plot, "skip the gnuplot figure");
  cmd->add_flag("--record", o->record, "write trajectory.mlt for 'modloco view' (docs/viewer.md)");
  cmd->add_option("--record-fps", o->record_fps, "frames per simulated second when recording")
      ->check(CLI::Range(0.01, 10000.0))
      ->capture_default_str();
  cmd->callback([&action, o] { action = [o] { return run(*o); }; });
}

}  // namespace modloco::cli
