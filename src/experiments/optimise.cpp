// Learning a gait as an experiment: the group, the problem, the evaluator (here or over MPI ranks) and the
// optimisation driver, into one folder; and the early check of an algorithm the demo makes.
#include <nlohmann/json.hpp>

#include "modloco/config.hpp"
#include "modloco/experiments.hpp"
#include "modloco/files.hpp"
#include "modloco/optim/gait_problem.hpp"
#include "modloco/parallel.hpp"
#include "modloco/version.hpp"
#include "optim/registry.hpp"

namespace modloco {

void check_algorithm(const std::string& algo, std::size_t dimension) {
  optim::Problem p;
  p.name = "check";
  p.lower.assign(dimension, 0.0);
  p.upper.assign(dimension, 1.0);
  p.sim_seconds = 1;
  p.fitness = [](const optim::Genes&) { return optim::Evaluation{0, "", 1}; };
  optim::detail::build_algorithm(algo, {}, 1, p);
}

OptimiseResult optimise_gait(const OptimiseSettings& o, const std::function<void(const optim::Progress&)>& progress,
                             const std::function<void(unsigned slots)>& on_start) {
  const Scenario& s = o.scenario;
  // the folder's state, checked before anything is made (a refused run leaves no folder behind)
  const std::filesystem::path checkpoint = o.out / "checkpoint";
  if (o.resume && !std::filesystem::exists(checkpoint))
    throw OutputDirError(checkpoint.string() + ": no checkpoint to resume from (drop --resume to start afresh)");
  if (!o.resume && std::filesystem::exists(checkpoint))
    throw OutputDirError(o.out.string() +
                         " already holds a checkpoint: resume it with --resume, or choose another folder");
  if (o.jobs == 0) throw ConfigError("--jobs", 0, "0", "optim: jobs must be at least 1, got 0");  // before the folder
  // the group and the problem come from modloco/optim/gait_problem.hpp, so that MPI ranks and sweeps build
  // exactly the problem built here
  const WorldState group = optim::load_gait_group(o.group, s);
  nlohmann::json meta = {{"group", o.group},
                         {"group_modules", group.modules.size()},
                         {"encoding", to_string(o.encoding)},
                         {"config", dump_toml(s)},
                         {"config_hash", config_hash(s)},
                         {"version", version()}};
  optim::Settings settings = o.optimiser;
  settings.meta_json = meta.dump();
  const optim::Problem problem = optim::gait_problem(s, group, o.encoding);
  // the folder is made, and locked (one run at a time), by run_optimisation once it has checked the algorithm
  std::unique_ptr<optim::BatchEvaluator> evaluator;
  try {
    if (o.mpi) {
      evaluator = std::make_unique<optim::MpiEvaluator>(
          problem, optim::gait_context(s, read_file(o.group), o.group, o.encoding), *o.mpi, o.jobs);
    } else {
      evaluator = optim::make_local_evaluator(problem, o.jobs);
    }
  } catch (const std::invalid_argument& err) {
    throw ConfigError("--jobs", 0, std::to_string(o.jobs), err.what());
  }
  OptimiseResult r;
  r.group_modules = group.modules.size();
  r.genes = problem.dimension();
  r.slots = evaluator->concurrency();
  if (on_start) on_start(r.slots);
  try {
    r.run = optim::run_optimisation(problem, *evaluator, settings, o.out, o.resume, progress);
  } catch (const std::invalid_argument& err) {
    throw ConfigError("optimise", 0, settings.algo, err.what());
  }
  return r;
}

}  // namespace modloco
