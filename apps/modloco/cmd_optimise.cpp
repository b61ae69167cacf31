// modloco optimise / modloco evaluate: learn a gait for an assembled group (seed ch. 4), and re-score a saved one.
#include <cstdio>
#include <iostream>
#include <optional>

#include "commands.hpp"
#include "modloco/config.hpp"
#include "modloco/experiments.hpp"
#include "modloco/optim/algorithms.hpp"
#include "modloco/optim/gait_problem.hpp"
#include "modloco/parallel.hpp"

namespace modloco::cli {

namespace {

struct OptimiseOptions {
  ScenarioFlags flags;
  std::string group, algo = "sa", encoding, budget = "600s", budget_stop = "exact", out;
  std::uint64_t seed = 1;
  unsigned jobs = 1;
  bool resume = false, allow_artifacts = false;
  std::vector<std::string> options;
};

int run_optimise(const OptimiseOptions& o) {
  // under mpirun/srun: rank 0 runs the algorithm, the other ranks evaluate what it sends (docs/optimisers.md)
  std::optional<MpiSession> mpi;
  if (!join_mpi("optimise", mpi)) return kExitBadInput;
  const bool distributed = mpi && mpi->size() > 1;
  if (distributed && mpi->rank() > 0) {
    if (o.jobs == 0) return kExitBadInput;  // rank 0 says why
    return optim::serve_evaluations(*mpi, optim::gait_problem_from_context, o.jobs);
  }

  const Scenario s = o.flags.build([&](Scenario& sc) {
    if (o.allow_artifacts) sc.locomotion.allow_artifacts = true;
  });
  optim::Settings settings;
  settings.algo = o.algo == "ga-phase" ? "ga-phase" : o.algo;
  settings.seed = o.seed;
  try {
    settings.budget_seconds = optim::parse_budget(o.budget);
  } catch (const std::invalid_argument& e) {
    throw ConfigError("--budget", 0, o.budget, e.what());
  }
  try {
    settings.budget_stop = optim::parse_budget_stop(o.budget_stop);
  } catch (const std::invalid_argument& e) {
    throw ConfigError("--budget-stop", 0, o.budget_stop, e.what());
  }
  // before the first evaluation: a budget below one population is spent whole on it (docs/optimisers.md)
  settings.note = [](const std::string& what) { std::cerr << "modloco: optimise: note: " << what << "\n"; };
  for (const auto& kv : o.options) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos) throw ConfigError("--option", 0, kv, "expected key=value");
    settings.options[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  Encoding e = optim::default_encoding(o.algo);
  if (!o.encoding.empty()) {
    try {
      e = parse_encoding(o.encoding);
    } catch (const std::invalid_argument& err) {
      throw ConfigError("--encoding", 0, o.encoding, err.what());
    }
  }
  OptimiseSettings run;
  run.scenario = s;
  // a shipped group by name is recorded by its path, so that evaluate finds the very file
  run.group = find_input(o.group, "--group", "groups", ".json");
  run.encoding = e;
  run.optimiser = settings;
  run.out = o.out;
  run.resume = o.resume;
  run.jobs = o.jobs;
  run.mpi = distributed ? &*mpi : nullptr;
  Progress progress("optimise");
  OptimiseResult result;
  try {
    result = optimise_gait(
        run,
        [&](const optim::Progress& p) {
          char buf[128];
          std::snprintf(buf, sizeof buf, "%s  best %.3f m  %llu evals",
                        optim::format_duration(p.sim_seconds).c_str(), p.best_fitness,
                        static_cast<unsigned long long>(p.evaluations));
          progress.update(p.fraction, buf);
        },
        [&](unsigned slots) {
          if (distributed)
            std::cerr << "modloco: optimise: evaluating on " << slots << " slots over " << mpi->size()
                      << " MPI ranks\n";
        });
  } catch (const optim::EvaluationLost& lost) {
    progress.done();
    std::cerr << "modloco: optimise: " << lost.what() << "\nmodloco: optimise: " << o.out
              << "/checkpoint holds every step finished before that; rerun the same command with --resume to "
                 "continue\n";
    if (distributed && lost.interrupted()) mpi->abort(kExitFailed);  // workers may still be busy
    return kExitFailed;
  }
  const optim::RunResult& r = result.run;
  progress.done();
  if (!r.lock_note.empty()) std::cerr << "modloco: optimise: note: " << r.lock_note << "\n";
  std::printf("%s on %zu modules (%s encoding, %zu genes): best %.4f m after %llu evaluations, %s simulated%s%s%s\n",
              o.algo.c_str(), result.group_modules, to_string(e), result.genes, r.best.fitness,
              static_cast<unsigned long long>(r.evaluations), optim::format_duration(r.sim_seconds).c_str(),
              r.cut ? " (stopped at the budget inside a step)" : "",
              r.status == optim::RunStatus::interrupted ? " [interrupted: --resume continues]" : "",
              r.resumed ? " (resumed)" : "");
  std::printf("wrote %s/best.json, log.csv, progress.png\n", o.out.c_str());
  return r.status == optim::RunStatus::interrupted ? kExitFailed : kExitOk;
}

struct EvaluateOptions {
  ScenarioFlags flags;
  std::string group, params;
  bool allow_artifacts = false;
  bool cross_engine = false;
  double cross_tolerance = -1;
};

int run_evaluate(const EvaluateOptions& o) {
  EvaluateSettings settings;
  settings.params = find_input(o.params, "--params", "gaits", ".json");
  settings.group = o.group.empty() ? "" : find_input(o.group, "--group", "groups", ".json");
  settings.scenario = [&](Scenario learned) {
    return o.flags.build_from(learned, [&](Scenario& sc) {
      if (o.allow_artifacts) sc.locomotion.allow_artifacts = true;
    });
  };
  settings.shipped_group = [&](const std::string& name) {
    return find_input(name, settings.params, "groups", ".json");
  };
  settings.cross_engine = o.cross_engine || o.cross_tolerance >= 0;
  settings.cross_tolerance = o.cross_tolerance;
  const EvaluateResult r = evaluate_saved_gait(settings);
  const Scenario& s = r.scenario;
  const Evaluation& ev = r.evaluation;
  const LocomotionParams& L = s.locomotion;
  std::printf("distance %.6f\n", ev.distance);
  std::printf("fitness %.6f\n", ev.fitness);
  if (ev.pretest_peak >= 0)
    std::printf("check pretest_peak %.4f rad (max %.4f), amplitude growth %.2f times sqrt(E)\n", ev.pretest_peak,
                s.module.joint_limit + L.saturation_margin, ev.pretest_growth);
  if (ev.pretest_phase_error >= 0)
    std::printf("info pretest_phase_error %.4f cycles (largest distance of an adaptive link from its target)\n",
                ev.pretest_phase_error);
  std::printf("check rise %.4f m (max %.4f)\n", ev.max_rise, L.max_rise);
  std::printf("check vertical_speed %.4f m/s (max %.4f)\n", ev.max_vertical_speed, L.max_vertical_speed);
  std::printf("check airborne %.4f s (max %.4f)\n", ev.max_airborne, L.max_airborne);
  std::printf("check penetration %.5f m (max %.5f)\n", ev.max_depth, L.max_depth);
  std::printf("check joint_excess %.4f rad (max %.4f)\n", ev.max_joint_excess, L.max_joint_excess);
  std::printf("check dock_shift %.5f m (max %.5f)\n", ev.max_dock_gap, L.max_dock_gap);
  std::printf("check solver_messages %d (max 0)\n", ev.solver_messages);
  for (const Evaluation::FinerRun& r : ev.finer_runs)
    std::printf("check step/%.0f %.6f m at step %g s (%+.1f %% of the distance; tolerance %.0f %%)\n",
                s.world.step / r.step, r.distance, r.step, 100 * (r.distance - ev.distance) / ev.distance,
                100 * L.half_step_tolerance);
  if (ev.finer_runs.empty())
    std::printf("check finer_steps not run (locomotion.step_checks %d; distance at most %.3f m or rejected before)\n",
                L.step_checks, L.half_step_min);
  if (!r.other_engine.empty()) {
    const Evaluation& x = r.other;
    const double d = x.rejected ? 0 : x.distance;
    char tol[64] = "none: reported only";
    if (o.cross_tolerance >= 0) std::snprintf(tol, sizeof tol, "%.0f %%", 100 * o.cross_tolerance);
    std::printf("check engine %s %.6f m on %s, %.6f m on %s (%+.1f %% of the distance; tolerance %s)%s%s\n",
                r.other_engine.c_str(), ev.distance, s.world.engine.c_str(), d, r.other_engine.c_str(),
                ev.distance > 0 ? 100 * (d - ev.distance) / ev.distance : 0.0, tol,
                x.rejected ? "; rejected there: " : "", x.rejected ? x.reason.c_str() : "");
  }
  std::printf("%s%s\n", ev.rejected ? "REJECTED: " : "accepted", ev.rejected ? ev.reason.c_str() : "");
  return ev.rejected ? kExitFailed : kExitOk;
}

}  // namespace

void add_optimise_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<OptimiseOptions>();
  auto* cmd = app.add_subcommand("optimise", "learn a gait for an assembled group (seed ch. 4)");
  o->flags.add_to(cmd);
  cmd->add_option("--group", o->group,
                  "group file (modloco group) or any world file (its largest group), or a shipped group by name")
      ->required();
  std::string names;
  for (const auto& a : optim::algorithms()) names += (names.empty() ? "" : ", ") + a.name;
  cmd->add_option("--algo", o->algo, "algorithm: " + names)->capture_default_str();
  cmd->add_option("--encoding", o->encoding, "network, phase or harmonic (default: the algorithm's, docs)");
  cmd->add_option("--budget", o->budget, "simulated time to spend: 600s, 90m, 5h")->capture_default_str();
  cmd->add_option("--budget-stop", o->budget_stop,
                  "exact: stop at the budget, inside a step if need be; step: finish the step (as before 2026-12-22)")
      ->type_name("RULE")
      ->capture_default_str();
  cmd->add_option("--seed", o->seed, "seed of every random stream")->capture_default_str();
  cmd->add_option("--jobs", o->jobs, "worker processes evaluating in parallel (per MPI rank under mpirun)")
      ->capture_default_str();
  cmd->add_option("--option", o->options, "algorithm option key=value (repeatable; docs/optimisers.md)");
  cmd->add_option("--out", o->out, "output folder")->required();
  cmd->add_flag("--resume", o->resume, "continue from the folder's checkpoint");
  cmd->add_flag("--allow-artifacts", o->allow_artifacts, "score as the seed did: no honesty checks");
  cmd->callback([&action, o] { action = [o] { return run_optimise(*o); }; });

  auto e = std::make_shared<EvaluateOptions>();
  auto* ev = app.add_subcommand("evaluate", "re-score a saved gait and print every honesty check");
  e->flags.add_to(ev);
  ev->add_option("--params", e->params, "best.json from modloco optimise, or a shipped gait by name")->required();
  ev->add_option("--group", e->group, "group file or shipped group (default: the one best.json names)");
  ev->add_flag("--allow-artifacts", e->allow_artifacts, "score as the seed did: no honesty checks");
  ev->add_flag("--cross-engine", e->cross_engine,
               "run the gait on the other engine too (world.engine ode <-> mujoco) and print both distances");
  ev->add_option("--cross-tolerance", e->cross_tolerance,
                 "with --cross-engine: reject when the other engine's distance differs by more than this share")
      ->type_name("FRACTION")
      ->check(CLI::Range(0.0, 1e6));
  ev->callback([&action, e] { action = [e] { return run_evaluate(*e); }; });
}

}  // namespace modloco::cli
