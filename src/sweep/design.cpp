// Sweep files: which command, which seed, how many repetitions, the base scenario and the swept axes.
#include <toml++/toml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

#include "config/toml_guard.hpp"
#include "modloco/config.hpp"
#include "modloco/files.hpp"
#include "modloco/rng.hpp"
#include "modloco/sweep.hpp"
#include "sweep/commands.hpp"

namespace modloco {

namespace {

// more runs than this is surely a typo (the seed's study is 3000)
constexpr std::size_t kMaxRuns = 10'000'000;

const ParamInfo* find_info(const std::string& key) {
  for (const auto& p : parameter_table())
    if (p.key == key) return &p;
  return nullptr;
}

int line_of(const toml::node& n) {
  return static_cast<int>(n.source().begin.line);
}

const char* toml_type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a float";
    case toml::node_type::boolean:
      return "a bool";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::table:
      return "a table";
    default:
      return "a date or time";
  }
}

std::string shortest(double v) {
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, end);
}

// a scalar node as set_param reads it; the TOML type must suit the parameter's
std::string leaf_text(const toml::node& n, const ParamInfo& p, const std::string& file) {
  auto wrong = [&] {
    throw ConfigError(file, line_of(n), p.key,
                      std::string("wrong type: ") + toml_type_name(n) + " (expected " +
                          (p.type == "integer" ? "an " : "a ") + p.type + ")");
  };
  if (p.type == "float") {
    if (auto f = n.value_exact<double>()) return shortest(*f);
    if (auto i = n.value_exact<std::int64_t>()) return std::to_string(*i);
  } else if (p.type == "integer") {
    if (auto i = n.value_exact<std::int64_t>()) return std::to_string(*i);
  } else if (p.type == "bool") {
    if (auto b = n.value_exact<bool>()) return *b ? "true" : "false";
  } else if (auto s = n.value_exact<std::string>()) {
    return *s;
  }
  wrong();
  return {};
}

// a command parameter's value (e.g. optimise.budget = "90m" or 5400) in canonical text, refusals at file:line
std::string command_value(const SweepDesign& d, const std::string& key, const toml::node& n) {
  std::string text;
  bool is_string = false;
  if (auto v = n.value_exact<std::string>()) {
    text = *v;
    is_string = true;
  } else if (auto f = n.value_exact<double>()) {
    text = shortest(*f);
  } else if (auto i = n.value_exact<std::int64_t>()) {
    text = std::to_string(*i);
  } else if (auto b = n.value_exact<bool>()) {
    text = *b ? "true" : "false";
  } else {
    throw ConfigError(d.source, line_of(n), key,
                      std::string("wrong type: ") + toml_type_name(n) + " (expected a string or a number)");
  }
  try {
    return detail::canonical_command_value(d.command, key, text, is_string);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(d.source, line_of(n), key, e.what());
  }
}

// a group file named by optimise.group, read now (relative to the sweep file) so that it travels with the runs
void read_command_file(SweepDesign& d, const std::string& key, const std::string& value, int line) {
  if (key != "optimise.group" || d.files.count(value)) return;
  std::filesystem::path p(value);
  if (p.is_relative()) p = std::filesystem::path(d.source).parent_path() / p;
  try {
    d.files[value] = read_file(p);
  } catch (const std::exception& e) {
    throw ConfigError(d.source, line, key, e.what());
  }
}

// set one key, reporting a refusal at file:line
void set_at(Scenario& s, const std::string& key, const std::string& text, const std::string& file, int line) {
  try {
    set_param(s, key, text, "");
  } catch (const ConfigError& e) {
    // set_param's message is ": key: problem" with an empty source
    std::string problem = e.what();
    const std::string prefix = ": " + key + ": ";
    if (problem.rfind(prefix, 0) == 0) problem = problem.substr(prefix.size());
    throw ConfigError(file, line, key, problem);
  }
}

// leaves of a (possibly nested) table as dotted keys, in the order they appear in the file
void flatten(const toml::table& t, const std::string& prefix,
             std::vector<std::pair<std::string, const toml::node*>>& out) {
  for (const auto& [k, node] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const auto* sub = node.as_table())
      flatten(*sub, key, out);
    else
      out.emplace_back(key, &node);
  }
}

std::vector<std::pair<std::string, const toml::node*>> leaves_in_file_order(const toml::table& t) {
  std::vector<std::pair<std::string, const toml::node*>> v;
  flatten(t, "", v);
  std::stable_sort(v.begin(), v.end(), [](const auto& a, const auto& b) {
    const auto& sa = a.second->source().begin;
    const auto& sb = b.second->source().begin;
    return sa.line != sb.line ? sa.line < sb.line : sa.column < sb.column;
  });
  return v;
}

std::string strip_validate_prefix(const ConfigError& e) {
  std::string m = e.what();
  const std::string prefix = e.file() + ": " + (e.key().empty() ? std::string() : e.key() + ": ");
  if (m.rfind(prefix, 0) == 0) m = m.substr(prefix.size());
  return m;
}

std::string setting_text(const SweepDesign& d, std::size_t setting) {
  const auto c = d.coordinates(setting);
  std::string t;
  for (std::size_t a = 0; a < d.axes.size(); ++a)
    t += (a ? ", " : "") + d.axes[a].key + " = " + d.axes[a].values[c[a]];
  return t.empty() ? "the base scenario" : t;
}

// a scenario for one setting, without the seed
Scenario setting_scenario(const SweepDesign& d, std::size_t setting) {
  Scenario s = d.base;
  const auto c = d.coordinates(setting);
  for (std::size_t a = 0; a < d.axes.size(); ++a)
    if (!detail::is_command_key(d.command, d.axes[a].key))
      set_at(s, d.axes[a].key, d.axes[a].values[c[a]], d.source, d.axes[a].line);
  return s;
}

// the command's own parameters of one setting, without the seed
std::map<std::string, std::string> setting_params(const SweepDesign& d, std::size_t setting) {
  std::map<std::string, std::string> p = d.command_base;
  const auto c = d.coordinates(setting);
  for (std::size_t a = 0; a < d.axes.size(); ++a)
    if (detail::is_command_key(d.command, d.axes[a].key)) p[d.axes[a].key] = d.axes[a].values[c[a]];
  return p;
}

std::string compute_fingerprint(const SweepDesign& d) {
  Scenario base = d.base;
  if (detail::sweep_command_spec(d.command).seed_in_scenario)
    set_param(base, sweep_seed_key(d.command), "0", "sweep");
  std::ostringstream o;
  o << "modloco-sweep-v1\ncommand=" << d.command << "\nseed=" << d.seed << "\nrepetitions=" << d.repetitions
    << "\nbase=" << config_hash(base) << "\n";
  for (const auto& a : d.axes) {
    o << "axis " << a.key << "=";
    for (std::size_t i = 0; i < a.values.size(); ++i) o << (i ? "," : "") << a.values[i];
    o << "\n";
  }
  // only commands with parameters of their own have these lines, so assemble sweeps keep their fingerprints
  for (const auto& [k, v] : d.command_base) o << "param " << k << "=" << v << "\n";
  for (const auto& [name, text] : d.files) o << "file " << name << "=" << fnv1a(text) << "\n";
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(fnv1a(o.str())));
  return buf;
}

const toml::table* subtable(const toml::table& root, const char* name, const std::string& file) {
  const toml::node* n = root.get(name);
  if (!n) return nullptr;
  if (const auto* t = n->as_table()) return t;
  throw ConfigError(file, line_of(*n), name,
                    std::string("must be a table ([") + name + "]), not " + toml_type_name(*n));
}

}  // namespace

std::size_t SweepDesign::settings() const {
  std::size_t n = 1;
  for (const auto& a : axes) n *= a.values.size();
  return n;
}

std::vector<std::size_t> SweepDesign::coordinates(std::size_t setting) const {
  std::vector<std::size_t> c(axes.size());
  for (std::size_t a = axes.size(); a-- > 0;) {
    c[a] = setting % axes[a].values.size();
    setting /= axes[a].values.size();
  }
  return c;
}

std::string sweep_seed_key(const std::string& command) {
  return detail::sweep_command_spec(command).seed_key;
}

std::uint64_t sweep_run_seed(std::uint64_t sweep_seed, std::uint64_t index) {
  // two bits dropped: the registry keeps seeds below 9.2e18
  return derive_seed(sweep_seed, index, "sweep-run") >> 2;
}

SweepDesign parse_sweep(const std::string& text, const std::string& source) {
  detail::refuse_non_ascii_outside_strings(text, source);
  toml::table root;
  try {
    root = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw ConfigError(source, static_cast<int>(e.source().begin.line), "",
                      std::string("TOML syntax: ") + std::string(e.description()));
  }
  SweepDesign d;
  d.source = source;
  d.text = text;
  for (const auto& [k, node] : root) {
    const std::string key(k.str());
    if (key != "sweep" && key != "base" && key != "vary" && key != "plot")
      throw ConfigError(source, line_of(node), key,
                        "unknown table (allowed: [sweep], [base], [vary], [plot])");
  }
  const toml::table* sw = subtable(root, "sweep", source);
  if (!sw) throw ConfigError(source, 0, "sweep", "missing [sweep] table (command, seed, repetitions)");

  std::string scenario_file;
  bool have_reps = false;
  for (const auto& [k, node] : *sw) {
    const std::string key = "sweep." + std::string(k.str());
    const int line = line_of(node);
    if (key == "sweep.command") {
      auto v = node.value_exact<std::string>();
      if (!v)
        throw ConfigError(source, line, key,
                          std::string("wrong type: ") + toml_type_name(node) + " (expected a string)");
      if (*v != "assemble" && *v != "optimise" && *v != "gaits")
        throw ConfigError(source, line, key,
                          "unknown command '" + *v + "' (allowed: " + detail::sweep_command_list() + ")");
      d.command = *v;
    } else if (key == "sweep.seed") {
      auto v = node.value_exact<std::int64_t>();
      if (!v)
        throw ConfigError(source, line, key,
                          std::string("wrong type: ") + toml_type_name(node) + " (expected an integer)");
      if (*v < 0)
        throw ConfigError(source, line, key,
                          "value " + std::to_string(*v) + " out of range (allowed: integer >= 0)");
      d.seed = static_cast<std::uint64_t>(*v);
    } else if (key == "sweep.repetitions") {
      auto v = node.value_exact<std::int64_t>();
      if (!v)
        throw ConfigError(source, line, key,
                          std::string("wrong type: ") + toml_type_name(node) + " (expected an integer)");
      if (*v < 1 || *v > 1'000'000)
        throw ConfigError(source, line, key,
                          "value " + std::to_string(*v) + " out of range (allowed: integer in [1, 1000000])");
      d.repetitions = static_cast<int>(*v);
      have_reps = true;
    } else if (key == "sweep.scenario") {
      auto v = node.value_exact<std::string>();
      if (!v)
        throw ConfigError(source, line, key,
                          std::string("wrong type: ") + toml_type_name(node) + " (expected a string)");
      scenario_file = *v;
    } else {
      throw ConfigError(source, line, key,
                        "unknown key (allowed in [sweep]: command, seed, repetitions, scenario)");
    }
  }
  if (d.command.empty())
    throw ConfigError(source, line_of(*sw), "sweep.command",
                      std::string("missing (allowed: ") + detail::sweep_command_list() + ")");
  if (!have_reps) throw ConfigError(source, line_of(*sw), "sweep.repetitions", "missing (integer >= 1)");
  const std::string seed_key = sweep_seed_key(d.command);

  if (!scenario_file.empty()) {
    std::filesystem::path p(scenario_file);
    if (p.is_relative()) p = std::filesystem::path(source).parent_path() / p;
    apply_toml_file(d.base, p);
  }
  std::vector<std::string> base_keys;
  if (const toml::table* base = subtable(root, "base", source)) {
    for (const auto& [key, node] : leaves_in_file_order(*base)) {
      base_keys.push_back(key);
      if (detail::is_command_key(d.command, key)) {
        if (key == seed_key)
          throw ConfigError(source, line_of(*node), key,
                            "each run's seed is derived from sweep.seed; set that instead");
        if (node->is_array())
          throw ConfigError(source, line_of(*node), key, "an array in [base]; swept values go in [vary]");
        d.command_base[key] = command_value(d, key, *node);
        read_command_file(d, key, d.command_base[key], line_of(*node));
        continue;
      }
      const ParamInfo* info = find_info(key);
      if (!info) {
        set_at(d.base, key, "", source, line_of(*node));  // names the unknown key, with a suggestion
        continue;
      }
      if (key == seed_key)
        throw ConfigError(source, line_of(*node), key,
                          "each run's seed is derived from sweep.seed; set that instead");
      if (node->is_array())
        throw ConfigError(source, line_of(*node), key, "an array in [base]; swept values go in [vary]");
      set_at(d.base, key, leaf_text(*node, *info, source), source, line_of(*node));
    }
  }
  if (const toml::table* vary = subtable(root, "vary", source)) {
    for (const auto& [key, node] : leaves_in_file_order(*vary)) {
      const int line = line_of(*node);
      const bool own = detail::is_command_key(d.command, key);
      const ParamInfo* info = own ? nullptr : find_info(key);
      if (!info && !own) {
        Scenario scratch;
        set_at(scratch, key, "", source, line);
        continue;
      }
      if (key == seed_key)
        throw ConfigError(source, line, key,
                          "each run's seed is derived from sweep.seed; use more repetitions instead");
      if (std::find(base_keys.begin(), base_keys.end(), key) != base_keys.end())
        throw ConfigError(source, line, key, "set in both [base] and [vary]");
      const toml::array* arr = node->as_array();
      if (!arr)
        throw ConfigError(
            source, line, key,
            std::string("wrong type: ") + toml_type_name(*node) + " (expected an array of values)");
      if (arr->empty()) throw ConfigError(source, line, key, "empty array (list at least one value)");
      SweepAxis axis{key, {}, line};
      for (const auto& el : *arr) {
        std::string canon;
        if (own) {
          canon = command_value(d, key, el);
          read_command_file(d, key, canon, line_of(el));
        } else {
          Scenario scratch = d.base;
          set_at(scratch, key, leaf_text(el, *info, source), source, line_of(el));
          canon = get_param(scratch, key);
        }
        if (std::find(axis.values.begin(), axis.values.end(), canon) != axis.values.end())
          throw ConfigError(source, line_of(el), key, "value " + canon + " listed twice");
        axis.values.push_back(std::move(canon));
      }
      d.axes.push_back(std::move(axis));
    }
  }
  std::size_t runs = static_cast<std::size_t>(d.repetitions);
  for (const auto& a : d.axes) {
    if (runs > kMaxRuns / a.values.size())
      throw ConfigError(source, a.line, a.key,
                        "the sweep would have more than " + std::to_string(kMaxRuns) + " runs");
    runs *= a.values.size();
  }

  // plot: explicit keys, or x = the last axis and curves = the one before it
  auto axis_named = [&](const std::string& k) {
    return std::any_of(d.axes.begin(), d.axes.end(), [&](const SweepAxis& a) { return a.key == k; });
  };
  if (const toml::table* plot = subtable(root, "plot", source)) {
    for (const auto& [k, node] : *plot) {
      const std::string key = "plot." + std::string(k.str());
      auto v = node.value_exact<std::string>();
      if (key != "plot.x" && key != "plot.curves")
        throw ConfigError(source, line_of(node), key, "unknown key (allowed in [plot]: x, curves)");
      if (!v)
        throw ConfigError(source, line_of(node), key,
                          std::string("wrong type: ") + toml_type_name(node) + " (expected a string)");
      if (!v->empty() && !axis_named(*v))
        throw ConfigError(source, line_of(node), key, "'" + *v + "' is not a key in [vary]");
      (key == "plot.x" ? d.plot.x : d.plot.curves) = *v;
    }
    if (d.plot.x.empty() && !d.plot.curves.empty())
      throw ConfigError(source, line_of(*plot), "plot.x", "missing while plot.curves is set");
    if (!d.plot.x.empty() && d.plot.x == d.plot.curves)
      throw ConfigError(source, line_of(*plot), "plot.curves", "the same key as plot.x");
  } else if (!d.axes.empty()) {
    d.plot.x = d.axes.back().key;
    if (d.axes.size() >= 2) d.plot.curves = d.axes[d.axes.size() - 2].key;
  }
  for (const auto& a : d.axes)
    if (a.key != d.plot.x && a.key != d.plot.curves) d.plot.figures.push_back(a.key);

  for (const auto& k : detail::required_command_keys(d.command)) {
    const bool swept = std::any_of(d.axes.begin(), d.axes.end(), [&](const SweepAxis& a) { return a.key == k; });
    if (!swept && !d.command_base.count(k))
      throw ConfigError(source, 0, k, "missing: set it in [base] (or list values in [vary])");
  }
  // every setting must make a valid scenario (and, for optimise, a valid problem and algorithm), checked now
  // rather than in the middle of the night
  for (std::size_t st = 0; st < d.settings(); ++st) {
    try {
      const Scenario sc = setting_scenario(d, st);
      validate(sc);
      detail::check_command_setting(d, sc, setting_params(d, st));
    } catch (const ConfigError& e) {
      throw ConfigError(source, 0, e.key(), "with " + setting_text(d, st) + ": " + strip_validate_prefix(e));
    } catch (const std::exception& e) {  // a group file that is no world file, for example
      throw ConfigError(source, 0, "", "with " + setting_text(d, st) + ": " + e.what());
    }
  }
  d.fingerprint = compute_fingerprint(d);
  return d;
}

SweepDesign load_sweep(const std::filesystem::path& file) {
  return parse_sweep(detail::read_toml_file(file), file.string());
}

SweepRun sweep_run(const SweepDesign& d, std::uint64_t index) {
  if (index >= d.runs())
    throw std::out_of_range("sweep: run " + std::to_string(index) + " of a sweep of " +
                            std::to_string(d.runs()));
  SweepRun r;
  r.index = index;
  r.setting = static_cast<std::size_t>(index / static_cast<std::uint64_t>(d.repetitions));
  r.repetition = static_cast<int>(index % static_cast<std::uint64_t>(d.repetitions));
  r.seed = sweep_run_seed(d.seed, index);
  r.scenario = setting_scenario(d, r.setting);
  r.params = setting_params(d, r.setting);
  if (detail::sweep_command_spec(d.command).seed_in_scenario)
    set_param(r.scenario, sweep_seed_key(d.command), std::to_string(r.seed), "sweep");
  else
    r.params[sweep_seed_key(d.command)] = std::to_string(r.seed);
  validate(r.scenario);
  return r;
}

}  // namespace modloco
