// modloco assemble: modules wander in the arena and dock; writes world.json and metrics.json.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <iostream>

#include "commands.hpp"
#include "modloco/assembly.hpp"
#include "modloco/config.hpp"
#include "modloco/demo.hpp"
#include "modloco/files.hpp"
#include "modloco/trajectory.hpp"
#include "modloco/version.hpp"
#include "modloco/world_file.hpp"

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
  const Scenario s = o.flags.build([&](Scenario& sc) {
    const std::pair<const std::string*, const char*> flags[] = {
        {&o.modules, "assembly.modules"}, {&o.time, "assembly.time"},  {&o.seed, "assembly.seed"},
        {&o.dmax, "dock.d_max_cm"},       {&o.lmax, "dock.l_max_cm"}, {&o.delta_max, "dock.delta_max_deg"}};
    for (const auto& [value, key] : flags)
      if (!value->empty()) set_param(sc, key, *value, "command line");
  });
  std::unique_ptr<World> world;
  double until = s.assembly.time;
  if (!o.load.empty()) {
    WorldState st;
    try {
      st = load_world_file(o.load);
    } catch (const WorldFileError& e) {
      std::cerr << "modloco: " << e.what() << "\n";
      return kExitBadInput;
    }
    // a world's clock is its steps at the step that took them: continued at another step (another world.step,
    // or the fast model's own) it would start from another time, or not run at all
    const double step = effective_step(s.world);
    if (std::abs(static_cast<double>(st.steps) * step - st.time) > 1e-9 * std::max(1.0, st.time)) {
      std::cerr << "modloco: " << o.load << ": steps: " << st.steps << " steps of " << step << " s are not its time "
                << st.time << " s: it was made with another time step or physics model (world.step, "
                   "world.fast_step, world.model); continue it with the settings that made it\n";
      return kExitBadInput;
    }
    const std::string hash = world_config_hash(read_file(o.load));
    if (!hash.empty() && hash != config_hash(s))
      std::cerr << "modloco: note: " << o.load << " was made with config " << hash << ", continuing with "
                << config_hash(s) << "\n";
    world = std::make_unique<World>(s, st);
    if (const std::string why = start_overlap_problem(*world); !why.empty()) {
      std::cerr << "modloco: " << o.load << ": modules: " << why << "\n";
      return kExitBadInput;
    }
    until = st.time + s.assembly.time;  // --time is the extra duration when continuing
  } else {
    world = make_assembly_world(s);
  }
  prepare_output_dir(o.out);
  std::optional<Recorder> rec;
  if (o.record) {
    rec.emplace(RecordSettings{.fps = o.record_fps}, std::string("modloco ") + version(), config_hash(s));
    rec->begin(*world, "assembly");
  }
  Progress progress("assemble");
  const AssemblyRun r = run_assembly(
      *world, until,
      [&](double f) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "t=%.0f/%.0f s  docks=%zu", world->time(), until, world->docks().size());
        progress.update(f, buf);
      },
      rec ? rec->observer() : std::function<void(const World&)>{});
  progress.done();
  if (rec) rec->end(*world);
  const std::filesystem::path out(o.out);
  if (!write_assembly_files(out, s, *world, r, !o.no_plot))  // canonicalises: --load continues with the same bits
    std::cerr << "modloco: note: gnuplot failed; metrics.gp left in " << o.out << "\n";
  const AssemblyMetrics& m = r.final_metrics;
  std::printf("%d modules, %.1f s simulated: %d docks, %d components, mean group size %.2f, "
              "%.2f connections per module, largest group %d%s\n",
              world->module_count(), world->time(), m.docks, m.components, m.mean_group_size,
              m.mean_connections_per_module, m.largest_group, r.exploded ? " [EXPLODED]" : "");
  if (r.exploded) std::printf("exploded: %s\n", r.explosion.c_str());
  if (rec) write_file_atomic(out / "trajectory.mlt", rec->encode());
  std::printf("wrote %s/world.json, metrics.json, metrics.csv%s\n", o.out.c_str(), rec ? ", trajectory.mlt" : "");
  return r.exploded ? kExitFailed : kExitOk;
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
