// The gait problem of seed ch. 4, built one way for every evaluator: in this process, in forked workers, on
// MPI ranks (from a context string, so ranks need no shared file system) and inside sweeps.
#include "modloco/optim/gait_problem.hpp"

#include <cstdio>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "modloco/config.hpp"
#include "modloco/files.hpp"
#include "modloco/group.hpp"
#include "modloco/world.hpp"
#include "modloco/world_file.hpp"

namespace modloco::optim {

namespace {

WorldState stood_group(const WorldState& w, const std::string& source, const Scenario& s) {
  const auto gs = world_groups(w);
  if (gs.empty()) throw ConfigError(source, 0, "modules", "the file holds no module");
  const WorldState g = stand_group(s.module, sub_world(w, gs.front()));
  if (!is_tree(g)) throw ConfigError(source, 0, "docks", "the group is not a tree (seed ch. 4 wires trees)");
  if (const std::string why = start_overlap_problem(World(s, g)); !why.empty())
    throw ConfigError(source, 0, "modules", why);
  return g;
}

// simulated seconds one evaluation costs when nothing is cut short (the half-step re-run is extra)
double nominal_cost(const Scenario& s, Encoding e) {
  const LocomotionParams& L = s.locomotion;
  const double pretest = e == Encoding::harmonic ? 0 : L.pretest_cycles / L.frequency;
  return pretest + L.settle + L.transition + L.eval_time;
}

}  // namespace

WorldState gait_group_from_text(std::string_view text, const std::string& source, const Scenario& s) {
  return stood_group(world_from_text(text, source), source, s);
}

WorldState load_gait_group(const std::filesystem::path& file, const Scenario& s) {
  return stood_group(load_world_file(file), file.string(), s);
}

Encoding default_encoding(const std::string& algo) {
  if (algo == "ga") return Encoding::network;
  if (algo == "ga-phase") return Encoding::phase;
  return Encoding::harmonic;
}

std::string gait_problem_name(const WorldState& group, Encoding e, PhaseGenome layout) {
  std::string name = std::string("gait/") + to_string(e);
  if (e == Encoding::phase && layout != PhaseGenome::seed) name += std::string("-") + to_string(layout);
  return name + "/" + std::to_string(group.modules.size());
}

Problem gait_problem(const Scenario& s, const WorldState& group, Encoding e) {
  const Wiring w = wire_group(static_cast<int>(group.modules.size()), group.docks);
  const PhaseGenome layout = parse_phase_genome(s.locomotion.phase_genome);
  Problem p;
  p.name = gait_problem_name(group, e, layout);
  char label[96];
  std::snprintf(label, sizeof label, "fitness: distance covered in %g s (m)", s.locomotion.eval_time);
  p.fitness_label = label;
  const std::size_t n = genome_size(w, e, layout);
  p.lower.assign(n, 0.0);
  p.upper.assign(n, 1.0);
  const auto b = genome_blocks(w, e, layout);
  for (std::size_t m = 0; m + 1 < b.size(); ++m) {
    std::vector<std::size_t> block;
    for (std::size_t k = b[m]; k < b[m + 1]; ++k) block.push_back(k);
    p.blocks.push_back(block);
  }
  p.sim_seconds = nominal_cost(s, e);
  p.fitness = [s, group, e](const Genes& genes) {
    const modloco::Evaluation ev = evaluate_genes(s, group, e, genes);
    Evaluation r;
    r.fitness = ev.fitness;
    r.info = ev.rejected ? ev.reason : "";
    r.sim_seconds = ev.sim_seconds;
    return r;
  };
  if (s.locomotion.step_check_policy == "best")
    // the finer-step re-runs only for a gait that would beat the run's best so far (docs/locomotion.md)
    p.fitness_given_best = [s, group, e](const Genes& genes, double best) {
      const modloco::Evaluation ev = evaluate_genes_for_best(s, group, e, genes, best);
      Evaluation r;
      r.fitness = ev.fitness;
      r.info = ev.rejected ? ev.reason : "";
      r.sim_seconds = ev.sim_seconds;
      return r;
    };
  return p;
}

std::string gait_context(const Scenario& s, const std::string& group_text, const std::string& group_source,
                         Encoding e) {
  return nlohmann::json{{"config", dump_toml(s)},
                        {"config_hash", config_hash(s)},
                        {"group", group_text},
                        {"group_source", group_source},
                        {"encoding", to_string(e)}}
      .dump();
}

Problem gait_problem_from_context(const std::string& context) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(context);
  } catch (const nlohmann::json::exception& e) {
    throw std::runtime_error(std::string("gait problem: damaged context: ") + e.what());
  }
  for (const char* k : {"config", "config_hash", "group", "group_source", "encoding"})
    if (!j.is_object() || !j.contains(k) || !j[k].is_string())
      throw std::runtime_error(std::string("gait problem: the context lacks ") + k);
  Scenario s;
  apply_toml(s, j["config"].get<std::string>(), "gait problem context");
  validate(s);
  if (config_hash(s) != j["config_hash"].get<std::string>())
    throw std::runtime_error("gait problem: config read back as " + config_hash(s) + ", sent as " +
                             j["config_hash"].get<std::string>());
  const WorldState g = gait_group_from_text(j["group"].get<std::string>(), j["group_source"].get<std::string>(), s);
  return gait_problem(s, g, parse_encoding(j["encoding"].get<std::string>()));
}

}  // namespace modloco::optim
