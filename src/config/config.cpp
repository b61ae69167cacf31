// Scenario files: TOML through toml++, checked key by key against the parameter table.
#include <algorithm>
#include <cmath>
#include <sstream>
#include <toml++/toml.h>

#include "config/param_registry.hpp"
#include "config/toml_guard.hpp"
#include "modloco/config.hpp"
#include "modloco/files.hpp"
#include "modloco/model.hpp"
#include "modloco/names.hpp"
#include "modloco/rng.hpp"
#include "modloco/types.hpp"

namespace modloco {

namespace {

// a bound as it is typed: integers without a decimal point
std::string bound_text(const ParamInfo& p, double v) {
  if (p.type == "integer") return std::to_string(static_cast<long long>(v));
  return detail::format_double(v);
}

std::string range_text(const ParamInfo& p) {
  if (p.type == "bool") return "true or false";
  if (p.type == "string") return "a string";
  std::ostringstream o;
  o << p.type << " in [" << bound_text(p, p.min) << ", " << bound_text(p, p.max) << "]";
  if (!p.unit.empty()) o << " " << p.unit;
  return o.str();
}

// a TOML basic string: quotes, backslashes and control characters escaped (a control character other than a tab
// may not stand in a basic string, so a string read from an escape would otherwise dump as invalid TOML: fuzz
// finding 10)
std::string toml_quoted(const std::string& v) {
  std::string q = "\"";
  for (char c : v) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      q += '\\';
      q += c;
    } else if (u < 0x20 || u == 0x7F) {
      char esc[8];
      std::snprintf(esc, sizeof esc, "\\u%04X", static_cast<unsigned>(u));
      q += esc;
    } else {
      q += c;
    }
  }
  return q + "\"";
}

// the table and the last part of a dotted key: "dock.d_max" -> {"dock", "d_max"}, "d_max" -> {"", "d_max"}
std::pair<std::string_view, std::string_view> split_key(std::string_view key) {
  const auto dot = key.rfind('.');
  if (dot == std::string_view::npos) return {{}, key};
  return {key.substr(0, dot), key.substr(dot + 1)};
}

// A misspelt key is nearly always its table's key with a typo or without its unit suffix ("d_max" for
// "d_max_cm"), or the right name in the wrong table. Scoring by the last part within the table finds those;
// the whole key's edit distance preferred 'dock.fmax' for 'dock.d_max' (2 edits against 3).
std::string unknown_key_message(std::string_view key) {
  const auto [table, last] = split_key(key);
  std::string best;
  std::size_t best_score = 4;
  for (const auto& p : detail::registry().params()) {
    const auto [ptable, plast] = split_key(p.info.key);
    const std::size_t other_table = ptable == table ? 0 : 1;
    std::size_t score = edit_distance(last, plast) + other_table;
    if (plast == last) score = other_table;
    else if (plast.size() > last.size() && plast.substr(0, last.size()) == last && plast[last.size()] == '_')
      score = std::min(score, 1 + other_table);
    if (score < best_score) {
      best_score = score;
      best = p.info.key;
    }
  }
  std::string msg = "unknown key";
  if (!best.empty()) msg += " (did you mean '" + best + "'?)";
  return msg + "; 'modloco config --dump' lists every key";
}

// check range and store; `v` already has the parameter's type
void store(Scenario& s, const detail::ParamDesc& d, const detail::Value& v, const std::string& file, int line) {
  const ParamInfo& p = d.info;
  auto bad = [&](const std::string& why) { throw ConfigError(file, line, p.key, why + " (allowed: " + range_text(p) + ")"); };
  if (p.type == "float") {
    const double x = std::get<double>(v);
    if (!std::isfinite(x)) bad("value is not finite");
    if (x < p.min || x > p.max) bad("value " + detail::format_double(x) + " out of range");
  } else if (p.type == "integer") {
    const auto x = std::get<std::int64_t>(v);
    // compared in long double (64-bit mantissa here), where every int64 is exact: as doubles 9200000000000000001
    // rounded to kMaxSeed and passed assembly.seed's bound
    const long double lx = static_cast<long double>(x);
    if (lx < static_cast<long double>(p.min) || lx > static_cast<long double>(p.max))
      bad("value " + std::to_string(x) + " out of range");
  }
  d.set(s, v);
}

void apply_table(Scenario& s, const toml::table& t, const std::string& prefix, const std::string& file) {
  for (const auto& entry : t) {
    // named, not a structured binding: clang 14 cannot capture those in the lambdas below
    const toml::key& k = entry.first;
    const toml::node& node = entry.second;
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    const int line = static_cast<int>(node.source().begin.line);
    if (const auto* sub = node.as_table()) {
      apply_table(s, *sub, key, file);
      continue;
    }
    const detail::ParamDesc* d = detail::find_param(key);
    if (!d) throw ConfigError(file, line, key, unknown_key_message(key));
    const std::string& type = d->info.type;
    auto wrong = [&](const char* got) {
      throw ConfigError(file, line, key, std::string("wrong type: ") + got + " (allowed: " + range_text(d->info) + ")");
    };
    auto got_name = [&]() -> const char* {
      switch (node.type()) {
        case toml::node_type::string: return "a string";
        case toml::node_type::integer: return "an integer";
        case toml::node_type::floating_point: return "a float";
        case toml::node_type::boolean: return "a bool";
        case toml::node_type::array: return "an array";
        default: return "a date or time";
      }
    };
    if (type == "float") {
      if (auto f = node.value_exact<double>()) store(s, *d, *f, file, line);
      else if (auto i = node.value_exact<std::int64_t>()) store(s, *d, static_cast<double>(*i), file, line);
      else wrong(got_name());
    } else if (type == "integer") {
      if (auto i = node.value_exact<std::int64_t>()) store(s, *d, *i, file, line);
      else wrong(got_name());
    } else if (type == "bool") {
      if (auto b = node.value_exact<bool>()) store(s, *d, *b, file, line);
      else wrong(got_name());
    } else {
      if (auto str = node.value_exact<std::string>()) store(s, *d, *str, file, line);
      else wrong(got_name());
    }
  }
}

}  // namespace

ConfigError::ConfigError(std::string file, int line, std::string key, const std::string& problem)
    : std::runtime_error(file + (line > 0 ? std::string(":") + std::to_string(line) : std::string()) + ": " +
                         (key.empty() ? std::string() : key + ": ") + problem),
      file_(std::move(file)),
      line_(line),
      key_(std::move(key)) {}

namespace detail {

const ParamRegistry& registry() {
  static const ParamRegistry r = [] {
    ParamRegistry reg;
    register_physics_params(reg);
    register_cpg_params(reg);
    register_locomotion_params(reg);
    return reg;
  }();
  return r;
}

const ParamDesc* find_param(std::string_view key) {
  for (const auto& p : registry().params())
    if (p.info.key == key) return &p;
  return nullptr;
}

std::string format_double(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, end);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

}  // namespace detail

const std::vector<ParamInfo>& parameter_table() {
  static const std::vector<ParamInfo> t = [] {
    std::vector<ParamInfo> v;
    for (const auto& p : detail::registry().params()) v.push_back(p.info);
    return v;
  }();
  return t;
}

void detail::refuse_non_ascii_outside_strings(std::string_view text, const std::string& source) {
  enum class In { code, comment, basic, literal, ml_basic, ml_literal } in = In::code;
  // A quote opens a string only where TOML's grammar lets a key or a value begin, so the guard follows that
  // grammar as far as it decides this: what the next token may be (`expect`), and the arrays and inline tables
  // open around it (`nest`). Anywhere else ("7lo'co", "=0\"a", a '[' inside a bare word) a quote is a syntax
  // error that toml++ may report only after lexing further, so the bytes after it stay code here and a non-ASCII
  // byte among them is refused (fuzz findings 6 and 8, docs/hardening.md).
  enum class Ex { key, key_end, bare_key, value, value_end, bare_value } ex = Ex::key;
  Ex after_string = Ex::value_end;  // what follows the string being read
  std::string nest;                 // '[' for an array, '{' for an inline table, innermost last
  int line = 1;
  auto run = [&](std::size_t i, char q) {  // quotes in a row from i
    std::size_t n = 0;
    while (i + n < text.size() && text[i + n] == q) ++n;
    return n;
  };
  auto inner = [&] { return nest.empty() ? '\0' : nest.back(); };
  const std::size_t bom = text.substr(0, 3) == "\xEF\xBB\xBF" ? 3 : 0;  // a UTF-8 byte order mark, as toml++ allows
  for (std::size_t i = bom; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      if (in == In::ml_basic || in == In::ml_literal) continue;
      if (in == In::basic || in == In::literal) ex = after_string;  // a single-line string ends (or is broken)
      in = In::code;
      if (inner() == '[') {  // an array goes on over lines
        if (ex == Ex::bare_value) ex = Ex::value_end;
      } else {  // a new line starts with a key or a table header (an inline table cannot span lines)
        nest.clear();
        ex = Ex::key;
      }
      continue;
    }
    switch (in) {
      case In::code: {
        if (static_cast<unsigned char>(c) >= 0x80)
          throw ConfigError(source, line, "", "non-ASCII character outside a string or a comment");
        if (c == '#') {
          in = In::comment;
          if (ex == Ex::bare_key) ex = Ex::key_end;
          if (ex == Ex::bare_value) ex = Ex::value_end;
          break;
        }
        if (c == ' ' || c == '\t') {
          if (ex == Ex::bare_key) ex = Ex::key_end;
          if (ex == Ex::bare_value) ex = Ex::value_end;
          break;
        }
        const bool quote = c == '"' || c == '\'';
        switch (ex) {
          case Ex::key:
            if (quote) {
              after_string = Ex::key_end;
            } else if (c == '[') {  // a table header, or the second bracket of [[...]]
            } else if (c == '}' && inner() == '{') {
              nest.pop_back();
              ex = Ex::value_end;
            } else if (c == '=') {
              ex = Ex::value;
            } else {
              ex = Ex::bare_key;
            }
            break;
          case Ex::key_end:
          case Ex::bare_key:
            if (c == '.') ex = Ex::key;
            else if (c == '=') ex = Ex::value;
            else if (c == ']') ex = Ex::value_end;  // the end of a table header: only a comment may follow
            else ex = Ex::bare_key;                 // quotes included: no string opens here
            break;
          case Ex::value:
            if (quote) {
              after_string = Ex::value_end;
            } else if (c == '[') {
              nest.push_back('[');
            } else if (c == '{') {
              nest.push_back('{');
              ex = Ex::key;
            } else if (c == ']' && inner() == '[') {
              nest.pop_back();
              ex = Ex::value_end;
            } else {
              ex = Ex::bare_value;
            }
            break;
          case Ex::value_end:
          case Ex::bare_value:
            if (c == ',' && inner() == '[') ex = Ex::value;
            else if (c == ',' && inner() == '{') ex = Ex::key;
            else if ((c == ']' && inner() == '[') || (c == '}' && inner() == '{')) {
              nest.pop_back();
              ex = Ex::value_end;
            }
            // anything else (a quote too) goes on as part of the bare word or the syntax error
            break;
        }
        if (quote && (ex == Ex::key || ex == Ex::value)) {
          // (three quotes open a multi-line string in a key's place too: TOML allows none there, but toml++ reads
          // one before it says so, fuzz finding 9)
          const bool multi = run(i, c) >= 3;
          in = c == '"' ? (multi ? In::ml_basic : In::basic) : (multi ? In::ml_literal : In::literal);
          if (multi) i += 2;
        }
        break;
      }
      case In::basic:
      case In::ml_basic:
        if (in == In::ml_basic) {
          // after a backslash in a multi-line string toml++ 3.3.0 skips whitespace and line ends (a line-ending
          // backslash) and asks its whitespace test about the first other character, which reaches the
          // unreachable branch for a non-ASCII one -- even in a valid file (fuzz finding 9, docs/hardening.md)
          if (c == '\\') {
            std::size_t j = i + 1;
            while (j < text.size() && (text[j] == ' ' || text[j] == '\t' || text[j] == '\r' || text[j] == '\n')) ++j;
            if (j < text.size() && static_cast<unsigned char>(text[j]) >= 0x80)
              throw ConfigError(source, line, "",
                                "non-ASCII character right after a backslash in a multi-line string (toml++ "
                                "3.3 cannot read it safely: write it as \\uXXXX)");
          }
          if (c == '\\' && i + 1 < text.size() && text[i + 1] != '\n') ++i;
          else if (c == '"' && run(i, '"') >= 3) {
            i += run(i, '"') - 1;  // up to two quotes before the closing three belong to the string
            in = In::code;
            ex = after_string;
          }
          break;
        }
        if (c == '\\' && i + 1 < text.size() && text[i + 1] != '\n') ++i;
        else if (c == '"') {
          in = In::code;
          ex = after_string;
        }
        break;
      case In::literal:
        if (c == '\'') {
          in = In::code;
          ex = after_string;
        }
        break;
      case In::ml_literal:
        if (c == '\'' && run(i, '\'') >= 3) {
          i += run(i, '\'') - 1;
          in = In::code;
          ex = after_string;
        }
        break;
      case In::comment:
        break;
    }
  }
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

void apply_toml(Scenario& s, std::string_view text, const std::string& source) {
  detail::refuse_non_ascii_outside_strings(text, source);
  toml::table t;
  try {
    t = toml::parse(text, source);
  } catch (const toml::parse_error& e) {
    throw ConfigError(source, static_cast<int>(e.source().begin.line), "",
                      std::string("TOML syntax: ") + std::string(e.description()));
  }
  apply_table(s, t, "", source);
}

std::string detail::read_toml_file(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) throw ConfigError(file.string(), 0, "", "cannot be read");
  try {
    return read_file(file, kMaxTomlBytes);
  } catch (const std::runtime_error& e) {
    const std::string prefix = file.string() + ": ";  // read_file names the path; ConfigError does too
    const std::string why = e.what();
    throw ConfigError(file.string(), 0, "", why.rfind(prefix, 0) == 0 ? why.substr(prefix.size()) : why);
  }
}

void apply_toml_file(Scenario& s, const std::filesystem::path& file) {
  apply_toml(s, detail::read_toml_file(file), file.string());
}

void set_param(Scenario& s, std::string_view key, std::string_view value, const std::string& source) {
  const detail::ParamDesc* d = detail::find_param(key);
  if (!d) throw ConfigError(source, 0, std::string(key), unknown_key_message(key));
  const std::string& type = d->info.type;
  const std::string text(value);
  auto bad = [&]() {
    throw ConfigError(source, 0, std::string(key), "cannot read '" + text + "' (allowed: " + range_text(d->info) + ")");
  };
  if (type == "float") {
    double x = 0;
    auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), x);
    if (ec != std::errc() || p != text.data() + text.size()) bad();
    store(s, *d, x, source, 0);
  } else if (type == "integer") {
    std::int64_t x = 0;
    auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), x);
    if (ec != std::errc() || p != text.data() + text.size()) bad();
    store(s, *d, x, source, 0);
  } else if (type == "bool") {
    if (text == "true" || text == "1") store(s, *d, true, source, 0);
    else if (text == "false" || text == "0") store(s, *d, false, source, 0);
    else bad();
  } else {
    store(s, *d, text, source, 0);
  }
}

std::string get_param(const Scenario& s, std::string_view key) {
  const detail::ParamDesc* d = detail::find_param(key);
  if (!d) throw ConfigError("", 0, std::string(key), "unknown key");
  const detail::Value v = d->get(s);
  if (auto b = std::get_if<bool>(&v)) return *b ? "true" : "false";
  if (auto i = std::get_if<std::int64_t>(&v)) return std::to_string(*i);
  if (auto x = std::get_if<double>(&v)) return detail::format_double(*x);
  return toml::value<std::string>(std::get<std::string>(v)).get();
}

void validate(const Scenario& s) {
  const std::string src = "scenario";
  if (choice_index(adapt_rule_names(), s.cpg.adapt_rule) < 0)
    throw ConfigError(src, 0, "cpg.adapt_rule", "'" + s.cpg.adapt_rule + "' is not " + choice_list(adapt_rule_names()));
  if (choice_index(phase_genome_names(), s.locomotion.phase_genome) < 0)
    throw ConfigError(src, 0, "locomotion.phase_genome",
                      "'" + s.locomotion.phase_genome + "' is not " + choice_list(phase_genome_names()));
  if (s.locomotion.step_check_policy != "every" && s.locomotion.step_check_policy != "best")
    throw ConfigError(src, 0, "locomotion.step_check_policy",
                      "'" + s.locomotion.step_check_policy + "' is not \"every\" or \"best\"");
  if (s.locomotion.finer_springs != "stiffer" && s.locomotion.finer_springs != "same")
    throw ConfigError(src, 0, "locomotion.finer_springs",
                      "'" + s.locomotion.finer_springs + "' is not \"stiffer\" or \"same\"");
  if (s.locomotion.solver != "quickstep" && s.locomotion.solver != "step")
    throw ConfigError(src, 0, "locomotion.solver", "'" + s.locomotion.solver + "' is not \"quickstep\" or \"step\"");
  if (const auto [key, message] = world_choice_problem(s.world); !key.empty()) throw ConfigError(src, 0, key, message);
  if (const auto [key, message] = hold_choice_problem(s.dock, s.module); !key.empty())
    throw ConfigError(src, 0, key, message);
  if (s.world.ground_damper > 0 && !(s.world.ground_spring > 0))
    throw ConfigError(src, 0, "world.ground_damper", "needs world.ground_spring > 0 (0 keeps contact_erp/cfm)");
  if (s.world.ground_spring > 0 && s.world.engine == "mujoco")
    throw ConfigError(src, 0, "world.ground_spring", "is not mapped to MuJoCo (world.engine \"mujoco\"); ODE only");
  if (s.world.engine == "mujoco" && !mujoco_available())
    throw ConfigError(src, 0, "world.engine",
                      "\"mujoco\" is not in this build (CMake option MODLOCO_MUJOCO, Debian package libmujoco-dev)");
  const double step = effective_step(s.world);
  const char* step_key = effective_step_key(s.world);
  if (s.wander.period < step)
    throw ConfigError(src, 0, "wander.period",
                      std::string("shorter than ") + step_key + " (" + detail::format_double(step) + " s)");
  if (s.assembly.sample_interval < step)
    throw ConfigError(src, 0, "assembly.sample_interval", std::string("shorter than ") + step_key);
  if (s.module.wheel_radius <= s.module.height / 2 && s.assembly.legs)
    throw ConfigError(src, 0, "module.wheel_radius",
                      "must exceed half the module height (" + detail::format_double(s.module.height / 2) +
                          " m) or the body drags on the ground");
  // centres are drawn in the disc of radius r_max, each keeping min_spacing from the others: the discs of
  // diameter min_spacing then fill the disc of radius r_max + min_spacing/2; random sequential placement jams
  // near a density of 0.547, so beyond half that area placement may never finish
  const double r_max = s.world.arena_radius - (s.module.long_length + s.module.short_length) / 2 - 0.01;
  const double footprint = s.assembly.modules * kPi * std::pow(s.assembly.min_spacing / 2, 2);
  const double area = kPi * std::pow(std::max(0.0, r_max) + s.assembly.min_spacing / 2, 2);
  if (footprint > 0.5 * area)
    throw ConfigError(src, 0, "assembly.modules",
                      std::to_string(s.assembly.modules) + " modules at min_spacing " +
                          detail::format_double(s.assembly.min_spacing) + " m do not fit an arena of radius " +
                          detail::format_double(s.world.arena_radius) + " m");
}

std::string dump_toml(const Scenario& s) {
  std::ostringstream o;
  o << "# modloco scenario (effective values)\n";
  std::string section;
  const Scenario defaults;
  for (const auto& p : detail::registry().params()) {
    if (p.quiet_at_default && p.get(s) == p.get(defaults)) continue;
    const auto dot = p.info.key.find('.');
    const std::string sec = p.info.key.substr(0, dot);
    if (sec != section) {
      o << "\n[" << sec << "]\n";
      section = sec;
    }
    const std::string value = get_param(s, p.info.key);
    std::string line = p.info.key.substr(dot + 1) + " = " + (p.info.type == "string" ? toml_quoted(value) : value);
    if (line.size() < 34) line.resize(34, ' ');
    o << line << " # " << p.info.doc << "; " << range_text(p.info) << "\n";
  }
  return o.str();
}

std::string parameters_markdown() {
  std::ostringstream o;
  const Scenario defaults;
  o << "| key | type | default | allowed | unit | meaning |\n|---|---|---|---|---|---|\n";
  for (const auto& p : detail::registry().params()) {
    o << "| `" << p.info.key << "` | " << p.info.type << " | " << get_param(defaults, p.info.key) << " | ";
    if (p.info.type == "float" || p.info.type == "integer")
      o << "[" << bound_text(p.info, p.info.min) << ", " << bound_text(p.info, p.info.max) << "]";
    o << " | " << p.info.unit << " | " << p.info.doc << " |\n";
  }
  return o.str();
}

std::string config_hash(const Scenario& s) {
  std::uint64_t h = fnv1a("modloco-config-v1");
  const Scenario defaults;
  for (const auto& p : detail::registry().params())
    if (!p.quiet_at_default || p.get(s) != p.get(defaults))
      h = fnv1a(p.info.key + "=" + get_param(s, p.info.key) + "\n", h);
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace modloco
