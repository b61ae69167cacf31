// One run of a sweep as a task (input and output bytes) and as a self-checking line of runs.jsonl.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "modloco/config.hpp"
#include "modloco/rng.hpp"
#include "modloco/sweep.hpp"
#include "modloco/version.hpp"
#include "sweep/commands.hpp"

namespace modloco {

using json = nlohmann::json;

namespace {

constexpr const char* kCheckKey = ",\"check\":\"";
// `,"check":"` + 16 hex digits + `"}`
constexpr std::size_t kCheckSuffix = 10 + 16 + 2;

std::string hex16(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

// a parameter's canonical text as a JSON value of its type
json typed_value(const std::string& key, const std::string& text) {
  for (const auto& p : parameter_table()) {
    if (p.key != key) continue;
    if (p.type == "float") return std::stod(text);
    if (p.type == "integer") return std::stoll(text);
    if (p.type == "bool") return text == "true";
    break;
  }
  return text;
}

// a field the writer wrote as a non-negative integer, or nothing: nlohmann turns a float into an integer type by
// a plain cast, undefined beyond the type's range (fuzz finding 7, docs/hardening.md)
std::optional<std::uint64_t> whole(const json& v) {
  if (v.is_number_unsigned()) return v.get<std::uint64_t>();
  return std::nullopt;
}
}  // namespace

const std::vector<std::string>& sweep_metric_names(const std::string& command) {
  return detail::sweep_command_spec(command).metrics;
}

std::string sweep_task_input(const SweepDesign& d, const SweepRun& r) {
  json t = {{"command", d.command}, {"config", dump_toml(r.scenario)}, {"config_hash", config_hash(r.scenario)}};
  const json extra = detail::command_task_input(d, r);
  if (!extra.is_null()) t["command_input"] = extra;
  return t.dump();
}

std::string run_sweep_task(const std::string& input) {
  const auto t0 = std::chrono::steady_clock::now();
  json in;
  try {
    in = json::parse(input);
  } catch (const json::exception& e) {
    throw std::runtime_error(std::string("sweep task: damaged input: ") + e.what());
  }
  if (!in.is_object() || !in.contains("command") || !in.contains("config") || !in.contains("config_hash"))
    throw std::runtime_error("sweep task: input lacks command, config or config_hash");
  Scenario s;
  apply_toml(s, in["config"].get<std::string>(), "sweep task");
  validate(s);
  // the scenario travels as text: it must read back to the very same values
  if (config_hash(s) != in["config_hash"].get<std::string>())
    throw std::runtime_error("sweep task: config read back as " + config_hash(s) + ", sent as " +
                             in["config_hash"].get<std::string>());
  const std::string command = in["command"].get<std::string>();
  const json result = detail::run_command(command, s, in.value("command_input", json()));
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return json{{"result", result}, {"wall_s", std::round(wall * 1000) / 1000}}.dump();
}

std::string encode_sweep_record(const SweepDesign& d, const SweepRun& r, const std::string& task_output,
                                const std::string& worker) {
  const json out = json::parse(task_output);
  json params = json::object();
  const auto c = d.coordinates(r.setting);
  for (std::size_t a = 0; a < d.axes.size(); ++a)
    params[d.axes[a].key] = detail::is_command_key(d.command, d.axes[a].key)
                                ? detail::typed_command_value(d.axes[a].key, d.axes[a].values[c[a]])
                                : typed_value(d.axes[a].key, d.axes[a].values[c[a]]);
  const json body = {{"run", r.index},
                     {"setting", r.setting},
                     {"repetition", r.repetition},
                     {"seed", r.seed},
                     {"params", params},
                     {"sweep", d.fingerprint},
                     {"config_hash", config_hash(r.scenario)},
                     {"result", out.at("result")},
                     {"wall_s", out.at("wall_s")},
                     {"worker", worker}};
  std::string text = body.dump();
  text.pop_back();  // the closing brace: the check closes the object
  return text + kCheckKey + hex16(fnv1a(text)) + "\"}";
}

std::optional<SweepRecord> decode_sweep_record(const SweepDesign& d, const std::string& line,
                                               std::string* why) {
  auto no = [&](const std::string& w) -> std::optional<SweepRecord> {
    if (why) *why = w;
    return std::nullopt;
  };
  if (line.size() < kCheckSuffix + 2) return no("too short");
  const std::size_t body_len = line.size() - kCheckSuffix;
  if (line.compare(body_len, 10, kCheckKey) != 0 || line.compare(line.size() - 2, 2, "\"}") != 0)
    return no("cut short (no check at its end)");
  const std::string_view body(line.data(), body_len);
  if (hex16(fnv1a(body)) != line.substr(body_len + 10, 16)) return no("check does not match its text");
  json j;
  try {
    j = json::parse(line);
  } catch (const json::exception&) {
    return no("not JSON");
  }
  try {
    if (j.at("sweep").get<std::string>() != d.fingerprint) return no("from another sweep");
    const auto run_field = whole(j.at("run")), setting = whole(j.at("setting")),
               repetition = whole(j.at("repetition")), seed = whole(j.at("seed"));
    if (!run_field || !setting || !repetition || !seed)
      return no("run, setting, repetition or seed is not a non-negative integer");
    const std::uint64_t run = *run_field;
    if (run >= d.runs())
      return no("run " + std::to_string(run) + " beyond the sweep's " + std::to_string(d.runs()));
    const SweepRun r = sweep_run(d, run);
    if (*setting != r.setting || *repetition != static_cast<std::uint64_t>(r.repetition) || *seed != r.seed ||
        j.at("config_hash").get<std::string>() != config_hash(r.scenario))
      return no("run " + std::to_string(run) +
                " does not match the sweep's setting, repetition, seed or config");
    SweepRecord rec;
    rec.run = run;
    rec.line = line;
    const json& res = j.at("result");
    // a metric the run lacks (null) is NaN here and left out of the statistics
    for (const auto& m : sweep_metric_names(d.command))
      rec.values.emplace_back(m, res.at(m).is_null() ? std::nan("") : res.at(m).get<double>());
    const std::string& flag = detail::sweep_command_spec(d.command).flag;
    rec.exploded = !flag.empty() && res.at(flag).get<bool>();
    return rec;
  } catch (const json::exception& e) {
    return no(std::string("missing or mistyped field: ") + e.what());
  }
}

}  // namespace modloco
