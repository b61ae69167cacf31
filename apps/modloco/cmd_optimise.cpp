// modloco optimise / modloco evaluate: learn a gait for an assembled group (seed ch. 4), and re-score a saved one.
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <optional>
#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "modloco/config.hpp"
#include "modloco/files.hpp"
#include "modloco/group.hpp"
#include "modloco/locomotion.hpp"
#include "modloco/optim/algorithms.hpp"
#include "modloco/optim/driver.hpp"
#include "modloco/optim/gait_problem.hpp"
#include "modloco/sweep.hpp"
#include "modloco/version.hpp"
#include "modloco/world_file.hpp"

namespace modloco::cli {

namespace {

// the group, the encoding and the problem come from the library (modloco/optim/gait_problem.hpp), so that MPI
// ranks and sweeps build exactly the problem this command builds
WorldState load_group(const std::string& path, const Scenario& s) {
  return optim::load_gait_group(path, s);
}

struct OptimiseOptions {
  ScenarioFlags flags;
  std::string group, algo = "sa", encoding, budget = "600s", out;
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
  // the folder's state, checked before anything is made (a refused run leaves no folder behind)
  const std::filesystem::path checkpoint = std::filesystem::path(o.out) / "checkpoint";
  if (o.resume && !std::filesystem::exists(checkpoint))
    throw OutputDirError(checkpoint.string() + ": no checkpoint to resume from (drop --resume to start afresh)");
  if (!o.resume && std::filesystem::exists(checkpoint))
    throw OutputDirError(o.out + " already holds a checkpoint: resume it with --resume, or choose another folder");
  if (o.jobs == 0) throw ConfigError("--jobs", 0, "0", "optim: jobs must be at least 1, got 0");  // before the folder
  // a shipped group by name is recorded by its path, so that evaluate finds the very file
  const std::string group_file = find_input(o.group, "--group", "groups", ".json");
  const WorldState group = load_group(group_file, s);
  nlohmann::json meta = {{"group", group_file},
                         {"group_modules", group.modules.size()},
                         {"encoding", to_string(e)},
                         {"config", dump_toml(s)},
                         {"config_hash", config_hash(s)},
                         {"version", version()}};
  settings.meta_json = meta.dump();
  const optim::Problem problem = optim::gait_problem(s, group, e);
  // the folder is made, and locked (one run at a time), by run_optimisation once it has checked the algorithm
  std::unique_ptr<optim::BatchEvaluator> evaluator;
  try {
    if (distributed) {
      evaluator = std::make_unique<optim::MpiEvaluator>(
          problem, optim::gait_context(s, read_file(group_file), group_file, e), *mpi, o.jobs);
      std::cerr << "modloco: optimise: evaluating on " << evaluator->concurrency() << " slots over "
                << mpi->size() << " MPI ranks\n";
    } else {
      evaluator = optim::make_local_evaluator(problem, o.jobs);
    }
  } catch (const std::invalid_argument& err) {
    throw ConfigError("--jobs", 0, std::to_string(o.jobs), err.what());
  }
  Progress progress("optimise");
  optim::RunResult r;
  try {
    r = optim::run_optimisation(problem, *evaluator, settings, o.out, o.resume, [&](const optim::Progress& p) {
      char buf[128];
      std::snprintf(buf, sizeof buf, "%s  best %.3f m  %llu evals", optim::format_duration(p.sim_seconds).c_str(),
                    p.best_fitness, static_cast<unsigned long long>(p.evaluations));
      progress.update(p.fraction, buf);
    });
  } catch (const std::invalid_argument& err) {
    throw ConfigError("optimise", 0, o.algo, err.what());
  } catch (const optim::EvaluationLost& lost) {
    progress.done();
    std::cerr << "modloco: optimise: " << lost.what() << "\nmodloco: optimise: " << o.out
              << "/checkpoint holds every step finished before that; rerun the same command with --resume to "
                 "continue\n";
    if (distributed && lost.interrupted()) mpi->abort(kExitFailed);  // workers may still be busy
    return kExitFailed;
  }
  progress.done();
  if (!r.lock_note.empty()) std::cerr << "modloco: optimise: note: " << r.lock_note << "\n";
  std::printf("%s on %zu modules (%s encoding, %zu genes): best %.4f m after %llu evaluations, %s simulated%s%s\n",
              o.algo.c_str(), group.modules.size(), to_string(e), problem.dimension(), r.best.fitness,
              static_cast<unsigned long long>(r.evaluations), optim::format_duration(r.sim_seconds).c_str(),
              r.status == optim::RunStatus::interrupted ? " [interrupted: --resume continues]" : "",
              r.resumed ? " (resumed)" : "");
  std::printf("wrote %s/best.json, log.csv, progress.png\n", o.out.c_str());
  return r.status == optim::RunStatus::interrupted ? kExitFailed : kExitOk;
}

struct EvaluateOptions {
  ScenarioFlags flags;
  std::string group, params;
  bool allow_artifacts = false;
};

// meta.group as optimise wrote it: as given on its command line, so relative to the folder it ran in, or, from a
// demo, "group.json" beside the best.json. The best.json's own folder is tried first: a folder moved or opened
// from elsewhere still finds its group.
std::string group_of(const std::string& params, const std::string& written) {
  namespace fs = std::filesystem;
  const fs::path p(written);
  std::error_code ec;
  if (p.is_relative() && fs::exists(fs::path(params).parent_path() / p, ec))
    return (fs::path(params).parent_path() / p).string();
  std::string found;
  try {
    found = find_input(written, params, "groups", ".json");
  } catch (const ConfigError&) {
    found.clear();  // not a shipped group either: said below
  }
  if (found.empty() || !fs::exists(found, ec))
    throw ConfigError(params, 0, "meta.group",
                      "cannot read '" + written + "': it is neither beside " + params +
                          " nor under the current folder, nor a shipped group; pass --group FILE");
  return found;
}

int run_evaluate(const EvaluateOptions& o) {
  std::string text;
  const std::string params = find_input(o.params, "--params", "gaits", ".json");
  try {
    text = read_file(params);
  } catch (const std::exception& e) {
    throw ConfigError("--params", 0, "", e.what());  // read_file names the path and the problem
  }
  nlohmann::json best;
  try {
    best = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    throw ConfigError(params, 0, "", std::string("not a best.json: ") + e.what());
  }
  if (!best.is_object()) throw ConfigError(params, 0, "", "not a best.json: expected a JSON object");
  const auto meta = best.value("meta", nlohmann::json::object());
  if (!meta.is_object()) throw ConfigError(params, 0, "meta", std::string("expected an object, found ") + meta.type_name());
  // the genes' shape first: a file that is no best.json at all is named as such before anything else is read
  if (!best.contains("genes")) throw ConfigError(params, 0, "genes", "missing");
  if (!best["genes"].is_array())
    throw ConfigError(params, 0, "genes", std::string("expected an array of numbers, found ") + best["genes"].type_name());
  std::vector<double> genes;
  for (const auto& g : best["genes"]) {
    if (!g.is_number()) throw ConfigError(params, 0, "genes", "not all numbers");
    genes.push_back(g.get<double>());
  }
  // every gait problem's genes are normalised to [0, 1] (gait_problem); the decoder would clamp anything else
  for (std::size_t i = 0; i < genes.size(); ++i)
    if (!(genes[i] >= 0.0 && genes[i] <= 1.0))
      throw ConfigError(params, 0, "genes[" + std::to_string(i) + "]",
                        "value " + nlohmann::json(genes[i]).dump() + " outside [0, 1]");
  // the scenario the gait was learned in, then the command line's own flags on top
  Scenario learned;
  if (meta.contains("config") && !meta["config"].is_string())
    throw ConfigError(params, 0, "meta.config", "expected the scenario as TOML text");
  if (meta.contains("config") && meta["config"].is_string())
    apply_toml(learned, meta["config"].get<std::string>(), params + " (meta.config)");
  const Scenario s = o.flags.build_from(learned, [&](Scenario& sc) {
    if (o.allow_artifacts) sc.locomotion.allow_artifacts = true;
  });
  for (const char* k : {"group", "encoding"})
    if (meta.contains(k) && !meta[k].is_string())
      throw ConfigError(params, 0, std::string("meta.") + k, std::string("expected a string, found ") + meta[k].type_name());
  if (o.group.empty() && meta.value("group", std::string()).empty())
    throw ConfigError(params, 0, "meta.group", "no group: pass --group FILE");
  const std::string group_path = !o.group.empty() ? find_input(o.group, "--group", "groups", ".json")
                                                  : group_of(params, meta["group"].get<std::string>());
  Encoding e = Encoding::harmonic;
  try {
    e = parse_encoding(meta.value("encoding", std::string("harmonic")));
  } catch (const std::invalid_argument& err) {
    throw ConfigError(params, 0, "meta.encoding", err.what());
  }
  const WorldState group = load_group(group_path, s);
  const Wiring w = wire_group(static_cast<int>(group.modules.size()), group.docks);
  if (genes.size() != genome_size(w, e))
    throw ConfigError(params, 0, "genes",
                      std::to_string(genes.size()) + " genes; the group needs " + std::to_string(genome_size(w, e)));
  const Evaluation ev = evaluate_genes(s, group, e, genes);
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
  ev->callback([&action, e] { action = [e] { return run_evaluate(*e); }; });
}

}  // namespace modloco::cli
