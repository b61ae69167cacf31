// A saved gait scored again: best.json read field by field, the group it names, one run with every honesty
// check.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "io/json_input.hpp"
#include "modloco/config.hpp"
#include "modloco/experiments.hpp"
#include "modloco/files.hpp"
#include "modloco/group.hpp"
#include "modloco/model.hpp"
#include "modloco/optim/gait_problem.hpp"

namespace modloco {

namespace {
// meta.group as optimise wrote it: as given on its command line, so relative to the folder it ran in, or, from a
// demo, "group.json" beside the best.json. The best.json's own folder is tried first: a folder moved or opened
// from elsewhere still finds its group.
std::string group_of(const EvaluateSettings& o, const std::string& written) {
  namespace fs = std::filesystem;
  const fs::path p(written);
  std::error_code ec;
  if (p.is_relative() && fs::exists(fs::path(o.params).parent_path() / p, ec))
    return (fs::path(o.params).parent_path() / p).string();
  if (fs::exists(p, ec)) return written;
  std::string found;
  try {
    if (o.shipped_group) found = o.shipped_group(written);
  } catch (const ConfigError&) {
    found.clear();  // not a shipped group either: said below
  }
  if (found.empty() || !fs::exists(found, ec))
    throw ConfigError(o.params, 0, "meta.group",
                      "cannot read '" + written + "': it is neither beside " + o.params +
                          " nor under the current folder, nor a shipped group; pass --group FILE");
  return found;
}
}  // namespace

EvaluateResult evaluate_saved_gait(const EvaluateSettings& o) {
  std::string text;
  try {
    text = read_file(o.params);
  } catch (const std::exception& e) {
    throw ConfigError("--params", 0, "", e.what());  // read_file names the path and the problem
  }
  nlohmann::json best;
  try {
    best = detail::parse_json_unique_keys(text);  // a key given twice is refused, as by every other loader
  } catch (const detail::DuplicateJsonKey& e) {
    throw ConfigError(o.params, 0, e.field(), "given twice in one object");
  } catch (const std::exception& e) {
    throw ConfigError(o.params, 0, "", std::string("not a best.json: ") + e.what());
  }
  if (!best.is_object()) throw ConfigError(o.params, 0, "", "not a best.json: expected a JSON object");
  const auto meta = best.value("meta", nlohmann::json::object());
  if (!meta.is_object())
    throw ConfigError(o.params, 0, "meta", std::string("expected an object, found ") + meta.type_name());
  // the genes' shape first: a file that is no best.json at all is named as such before anything else is read
  if (!best.contains("genes")) throw ConfigError(o.params, 0, "genes", "missing");
  if (!best["genes"].is_array())
    throw ConfigError(o.params, 0, "genes",
                      std::string("expected an array of numbers, found ") + best["genes"].type_name());
  std::vector<double> genes;
  for (const auto& g : best["genes"]) {
    if (!g.is_number()) throw ConfigError(o.params, 0, "genes", "not all numbers");
    genes.push_back(g.get<double>());
  }
  // every gait problem's genes are normalised to [0, 1] (gait_problem); the decoder would clamp anything else
  for (std::size_t i = 0; i < genes.size(); ++i)
    if (!(genes[i] >= 0.0 && genes[i] <= 1.0))
      throw ConfigError(o.params, 0, "genes[" + std::to_string(i) + "]",
                        "value " + nlohmann::json(genes[i]).dump() + " outside [0, 1]");
  // the scenario the gait was learned in, then the caller's changes on top (the command line's flags)
  Scenario learned;
  if (meta.contains("config") && !meta["config"].is_string())
    throw ConfigError(o.params, 0, "meta.config", "expected the scenario as TOML text");
  if (meta.contains("config") && meta["config"].is_string())
    apply_toml(learned, meta["config"].get<std::string>(), o.params + " (meta.config)");
  EvaluateResult result;
  if (o.scenario) {
    result.scenario = o.scenario(learned);
  } else {
    validate(learned);
    result.scenario = learned;
  }
  const Scenario& s = result.scenario;
  for (const char* k : {"group", "encoding"})
    if (meta.contains(k) && !meta[k].is_string())
      throw ConfigError(o.params, 0, std::string("meta.") + k,
                        std::string("expected a string, found ") + meta[k].type_name());
  if (o.group.empty() && meta.value("group", std::string()).empty())
    throw ConfigError(o.params, 0, "meta.group", "no group: pass --group FILE");
  const std::string group_path = !o.group.empty() ? o.group : group_of(o, meta["group"].get<std::string>());
  Encoding e = Encoding::harmonic;
  try {
    e = parse_encoding(meta.value("encoding", std::string("harmonic")));
  } catch (const std::invalid_argument& err) {
    throw ConfigError(o.params, 0, "meta.encoding", err.what());
  }
  const WorldState group = optim::load_gait_group(group_path, s);
  const Wiring w = wire_group(static_cast<int>(group.modules.size()), group.docks);
  const std::size_t wanted = genome_size(w, e, parse_phase_genome(s.locomotion.phase_genome));
  if (genes.size() != wanted)
    throw ConfigError(o.params, 0, "genes",
                      std::to_string(genes.size()) + " genes; the group needs " + std::to_string(wanted));
  result.evaluation = evaluate_genes(s, group, e, genes);
  if (!o.cross_engine) return result;
  result.other_engine = other_engine(s.world.engine);
  Scenario there = s;
  there.world.engine = result.other_engine;
  if (there.world.engine == "mujoco" && !mujoco_available())
    throw ConfigError("--cross-engine", 0, "world.engine",
                      "\"mujoco\" is not in this build (CMake option MODLOCO_MUJOCO, Debian package libmujoco-dev)");
  result.other = evaluate_genes(there, group, e, genes);
  Evaluation& ev = result.evaluation;
  if (o.cross_tolerance < 0 || ev.rejected) return result;
  const double d = result.other.rejected ? 0 : result.other.distance;
  const double change = ev.distance > 0 ? (d - ev.distance) / ev.distance : 0;
  if (std::abs(change) > o.cross_tolerance) {
    char buf[400];
    std::snprintf(buf, sizeof buf, "engine-dependent: %.3f m on %s, %.3f m on %s (%+.0f %%, tolerance %.0f %%)%s%s",
                  ev.distance, s.world.engine.c_str(), d, result.other_engine.c_str(), 100 * change,
                  100 * o.cross_tolerance, result.other.rejected ? ", rejected there: " : "",
                  result.other.rejected ? result.other.reason.c_str() : "");
    ev.rejected = true;
    ev.reason = buf;
    ev.fitness = 0;
  }
  return result;
}

std::string other_engine(const std::string& engine) { return engine == "mujoco" ? "ode" : "mujoco"; }

}  // namespace modloco
