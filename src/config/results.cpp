#include "modloco/results.hpp"

#include <nlohmann/json.hpp>

#include "modloco/config.hpp"
#include "modloco/version.hpp"

namespace modloco {

using json = nlohmann::json;

namespace {
json metrics_json(const AssemblyMetrics& m) {
  return {{"components", m.components},
          {"mean_group_size", m.mean_group_size},
          {"mean_connections_per_module", m.mean_connections_per_module},
          {"docks", m.docks},
          {"largest_group", m.largest_group},
          {"singletons", m.singletons},
          {"mean_docked_group_size", m.mean_docked_group_size}};
}
}  // namespace

std::string assembly_metrics_json(const Scenario& s, const World& world, const AssemblyRun& run) {
  json series = {{"time", json::array()},
                 {"components", json::array()},
                 {"mean_group_size", json::array()},
                 {"mean_connections_per_module", json::array()},
                 {"docks", json::array()},
                 {"largest_group", json::array()}};
  for (const auto& smp : run.series) {
    series["time"].push_back(smp.time);
    series["components"].push_back(smp.metrics.components);
    series["mean_group_size"].push_back(smp.metrics.mean_group_size);
    series["mean_connections_per_module"].push_back(smp.metrics.mean_connections_per_module);
    series["docks"].push_back(smp.metrics.docks);
    series["largest_group"].push_back(smp.metrics.largest_group);
  }
  json docks = json::array();
  for (const Dock& d : world.docks())
    docks.push_back({{"a", d.a.module}, {"face_a", face_name(d.a.face)}, {"b", d.b.module},
                     {"face_b", face_name(d.b.face)}, {"time", d.time}});
  json groups_j = json::array();
  for (const auto& g : groups(world.module_count(), world.docks())) groups_j.push_back(g);
  const DockingStats& st = world.docking_stats();
  json doc = metrics_json(run.final_metrics);
  doc["modules"] = world.module_count();
  doc["exploded"] = run.exploded;
  doc["explosion"] = run.explosion;
  doc["solver_messages"] = world.solver_messages();
  doc["solver_fallbacks"] = world.solver_fallbacks();
  doc["sim_time"] = world.time();
  doc["steps"] = world.steps();
  doc["seed"] = s.assembly.seed;
  doc["config_hash"] = config_hash(s);
  doc["version"] = version();
  doc["groups"] = groups_j;
  doc["dock_list"] = docks;
  doc["docking_tests"] = {{"tested", st.tested},       {"accepted", st.accepted}, {"refused_face", st.refused_face},
                          {"refused_d", st.refused_d}, {"refused_l", st.refused_l}, {"refused_delta", st.refused_delta}};
  doc["series"] = series;
  doc["config"] = dump_toml(s);
  return doc.dump(1) + "\n";
}

}  // namespace modloco
