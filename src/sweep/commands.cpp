// The commands a sweep can run: assemble (the docking study), optimise (one whole optimisation per run) and
// gaits (the quadruped transition experiment per run). Each has a seed key, metrics, figure panels and a run.
#include "sweep/commands.hpp"

#include <stdlib.h>
#include <unistd.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>

#include "modloco/assembly.hpp"
#include "modloco/config.hpp"
#include "modloco/cpg/gaits.hpp"
#include "modloco/optim/algorithms.hpp"
#include "modloco/optim/driver.hpp"
#include "modloco/optim/gait_problem.hpp"
#include "modloco/results.hpp"
#include "optim/registry.hpp"

namespace modloco::detail {

using json = nlohmann::json;

namespace {

constexpr const char* kGroup = "optimise.group";
constexpr const char* kAlgo = "optimise.algo";
constexpr const char* kEncoding = "optimise.encoding";
constexpr const char* kBudget = "optimise.budget";
constexpr const char* kOption = "optimise.option.";

std::string shortest(double v) {
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, end);
}

std::vector<std::string> gaits_metrics() {
  std::vector<std::string> m = {"mean_s", "converged", "diverged", "start_failed"};
  for (int from = 0; from < cpg::kGaitCount; ++from)
    for (int to = 0; to < cpg::kGaitCount; ++to)
      if (from != to) {
        const std::string t = std::string(cpg::gait_name(from)) + "_" + cpg::gait_name(to);
        m.push_back(t + "_mean_s");
        m.push_back(t + "_converged");
      }
  m.push_back("improved_mean_s");
  m.push_back("improved_converged");
  return m;
}

const std::vector<SweepCommandSpec>& specs() {
  static const std::vector<SweepCommandSpec> v = {
      {"assemble",
       "assembly.seed",
       true,
       {"components", "mean_group_size", "mean_connections_per_module", "docks", "largest_group", "singletons"},
       "exploded",
       false,
       {{{"components", "components"},
         {"mean_group_size", "mean group size"},
         {"mean_connections_per_module", "connections per module"}}}},
      {"optimise",
       "optimise.seed",
       false,
       {"best_fitness", "evaluations", "sim_seconds", "found_at_seconds", "rejected", "rejected_share"},
       "",
       false,
       {{{"best_fitness", "best fitness (distance, m)"},
         {"found_at_seconds", "simulated time to the best (s)"},
         {"rejected_share", "share of evaluations rejected"}}}},
      {"gaits",
       "gaits.seed",
       true,
       gaits_metrics(),
       "",
       true,
       {{{"mean_s", "mean transition time (s)"},
         {"converged", "share of trials converged"},
         {"diverged", "trials diverged"}}}},
  };
  return v;
}

// the reason's category: "airborne: centre of mass rose ..." -> "airborne"
std::string reason_category(const std::string& info) {
  return info.substr(0, info.find(':'));
}

json optimise_result(const Scenario& s, const json& in) {
  const json& p = in.at("params");
  const std::string group_name = p.at(kGroup).get<std::string>();
  const WorldState group =
      optim::gait_group_from_text(in.at("files").at(group_name).get<std::string>(), group_name, s);
  const std::string algo = p.value(kAlgo, std::string("sa"));
  const Encoding e = p.contains(kEncoding) ? parse_encoding(p.at(kEncoding).get<std::string>())
                                           : optim::default_encoding(algo);
  optim::Problem problem = optim::gait_problem(s, group, e);
  // count what the evaluations said, as they happen (the evaluator runs in this process)
  auto rejected = std::make_shared<std::map<std::string, std::uint64_t>>();
  auto evaluated = std::make_shared<std::uint64_t>(0);
  auto count = [rejected, evaluated](optim::Evaluation ev) {
    ++*evaluated;
    if (!ev.info.empty()) ++(*rejected)[reason_category(ev.info)];
    return ev;
  };
  problem.fitness = [f = problem.fitness, count](const optim::Genes& g) { return count(f(g)); };
  if (problem.fitness_given_best)
    problem.fitness_given_best = [f = problem.fitness_given_best, count](const optim::Genes& g, double best) {
      return count(f(g, best));
    };
  optim::Settings st;
  st.algo = algo;
  st.seed = std::stoull(p.at("optimise.seed").get<std::string>());
  st.budget_seconds = optim::parse_budget(p.value(kBudget, std::string("600")));
  for (auto it = p.begin(); it != p.end(); ++it)
    if (it.key().rfind(kOption, 0) == 0) st.options[it.key().substr(std::string(kOption).size())] = it.value();
  st.handle_signals = false;  // the sweep decides when to stop
  optim::SerialEvaluator evaluator(problem);
  // the driver writes its files as it goes; here they only live for the run
  std::string tmpl = (std::filesystem::temp_directory_path() / "modloco-sweep-optimise-XXXXXX").string();
  if (!::mkdtemp(tmpl.data())) throw std::runtime_error("sweep: cannot make a scratch folder for an optimise run");
  const std::filesystem::path dir(tmpl);
  optim::RunResult r;
  try {
    r = optim::run_optimisation(problem, evaluator, st, dir, false);
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove_all(dir, ec);
    throw;
  }
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  std::uint64_t n_rejected = 0;
  json by = json::object();
  for (const auto& [k, v] : *rejected) {
    by[k] = v;
    n_rejected += v;
  }
  json genes = json::array();
  for (double g : r.best_genes) genes.push_back(g);
  const char* status = r.status == optim::RunStatus::complete ? "complete"
                       : r.status == optim::RunStatus::stalled ? "stalled"
                                                               : "interrupted";
  return {{"best_fitness", r.best.fitness},
          {"best_info", r.best.info},
          {"best_genes", genes},
          {"evaluations", r.evaluations},
          {"simulated_evaluations", *evaluated},
          {"sim_seconds", r.sim_seconds},
          {"steps", r.steps},
          {"status", status},
          {"found_at_evaluation", r.best_at_evaluation},
          {"found_at_seconds", r.best_at_seconds},
          {"rejected", n_rejected},
          {"rejected_share", *evaluated ? static_cast<double>(n_rejected) / static_cast<double>(*evaluated) : 0.0},
          {"rejected_by", by},
          {"unused_prefetch", r.unused_prefetch},
          {"algo", algo},
          {"encoding", to_string(e)},
          {"problem", problem.name},
          {"genes", problem.dimension()},
          {"budget_seconds", st.budget_seconds},
          {"seed", st.seed},
          {"config_hash", config_hash(s)}};
}

json number_or_null(double v) {
  return std::isfinite(v) ? json(v) : json(nullptr);
}

json gaits_result(const Scenario& s) {
  // one thread: the sweep runs several runs at once, and the result does not depend on it
  const cpg::GaitsResult g = cpg::run_gaits(s, 1);
  json r;
  auto variant = [&](const cpg::VariantResult& v, const std::string& prefix, bool detail) {
    double sum = 0;
    int conv = 0, trials = 0, diverged = 0, start_failed = 0;
    for (const auto& t : v.trials) {
      ++trials;
      diverged += t.diverged ? 1 : 0;
      start_failed += t.start_failed ? 1 : 0;
      if (t.converged) {
        ++conv;
        sum += t.time_s;
      }
    }
    r[prefix + "mean_s"] = conv ? json(sum / conv) : json(nullptr);
    r[prefix + "converged"] = trials ? static_cast<double>(conv) / trials : 0.0;
    if (!detail) return;
    r["trials"] = trials;
    r["diverged"] = diverged;
    r["start_failed"] = start_failed;
    for (int from = 0; from < cpg::kGaitCount; ++from)
      for (int to = 0; to < cpg::kGaitCount; ++to) {
        if (from == to) continue;
        const auto& st = v.stats[static_cast<std::size_t>(from)][static_cast<std::size_t>(to)];
        const std::string t = std::string(cpg::gait_name(from)) + "_" + cpg::gait_name(to);
        r[t + "_mean_s"] = st.converged ? number_or_null(st.mean_s) : json(nullptr);
        r[t + "_sd_s"] = st.converged > 1 ? number_or_null(st.sd_s) : json(nullptr);
        r[t + "_converged"] = st.fraction();
      }
    json drift = json::object();
    for (const auto& d : v.drift)
      drift[cpg::gait_name(d.gait)] = {
          {"reached", d.reached},
          {"diverged", d.diverged},
          {"amplitude_growth_deg", d.reached ? number_or_null(d.amplitude_deg_end - s.gaits.amplitude_deg) : json(nullptr)},
          {"weight_slope_max_per_s", d.reached ? number_or_null(d.weight_slope_max) : json(nullptr)}};
    r["drift"] = drift;
  };
  variant(g.variants.at(0), "", true);
  if (g.variants.size() > 1) {
    variant(g.variants[1], "improved_", false);
  } else {
    r["improved_mean_s"] = nullptr;
    r["improved_converged"] = nullptr;
  }
  r["config_hash"] = config_hash(s);
  return r;
}

json assemble_result(const Scenario& s) {
  auto world = make_assembly_world(s);
  const AssemblyRun run = run_assembly(*world, s.assembly.time);
  const json full = json::parse(assembly_metrics_json(s, *world, run));
  json r;
  for (const char* k : {"components", "mean_group_size", "mean_connections_per_module", "docks",
                        "largest_group", "singletons", "mean_docked_group_size", "exploded", "explosion",
                        "solver_messages", "solver_fallbacks", "sim_time", "steps", "docking_tests", "config_hash",
                        "version"})
    r[k] = full.at(k);
  json sizes = json::array();
  for (const auto& g : full.at("groups")) sizes.push_back(g.size());
  r["group_sizes"] = sizes;
  return r;
}

}  // namespace

const SweepCommandSpec& sweep_command_spec(const std::string& command) {
  for (const auto& s : specs())
    if (s.name == command) return s;
  throw std::invalid_argument("sweep: unknown command '" + command + "'");
}

const char* sweep_command_list() {
  return "\"assemble\", \"optimise\", \"gaits\"";
}

bool is_command_key(const std::string& command, const std::string& key) {
  return command == "optimise" && key.rfind("optimise.", 0) == 0;
}

std::string canonical_command_value(const std::string& command, const std::string& key, const std::string& text,
                                    bool toml_string) {
  if (!is_command_key(command, key)) throw std::invalid_argument("not a parameter of " + command);
  auto need_string = [&] {
    if (!toml_string) throw std::invalid_argument("wrong type (expected a string)");
  };
  if (key == kGroup) {
    need_string();
    if (text.empty()) throw std::invalid_argument("empty (a group file, e.g. data/groups/chain4.json)");
    return text;
  }
  if (key == kAlgo) {
    need_string();
    std::string names;
    for (const auto& a : optim::algorithms()) {
      if (a.name == text) return text;
      names += (names.empty() ? "" : ", ") + a.name;
    }
    throw std::invalid_argument("unknown algorithm '" + text + "' (allowed: " + names + ")");
  }
  if (key == kEncoding) {
    need_string();
    return to_string(parse_encoding(text));  // throws naming the allowed ones
  }
  if (key == kBudget) return shortest(optim::parse_budget(text));  // "90m" and 5400 are one value
  if (key.rfind(kOption, 0) == 0 && key.size() > std::string(kOption).size()) return text;
  if (key == "optimise.seed") throw std::invalid_argument("each run's seed is derived from sweep.seed");
  throw std::invalid_argument(
      "unknown key (allowed: optimise.group, optimise.algo, optimise.encoding, optimise.budget, "
      "optimise.option.<name>, and scenario keys)");
}

json typed_command_value(const std::string& key, const std::string& text) {
  if (key == kBudget) return std::stod(text);
  return text;
}

std::vector<std::string> required_command_keys(const std::string& command) {
  if (command == "optimise") return {kGroup};
  return {};
}

void check_command_setting(const SweepDesign& d, const Scenario& s, const std::map<std::string, std::string>& p) {
  if (d.command == "gaits") {
    cpg::validate_gaits(s);
    return;
  }
  if (d.command != "optimise") return;
  const auto g = p.find(kGroup);
  if (g == p.end()) throw ConfigError(d.source, 0, kGroup, "missing (the group file to optimise a gait for)");
  const WorldState group = optim::gait_group_from_text(d.files.at(g->second), g->second, s);
  const std::string algo = p.count(kAlgo) ? p.at(kAlgo) : "sa";
  const Encoding e = p.count(kEncoding) ? parse_encoding(p.at(kEncoding)) : optim::default_encoding(algo);
  optim::detail::Options options;
  for (const auto& [k, v] : p)
    if (k.rfind(kOption, 0) == 0) options[k.substr(std::string(kOption).size())] = v;
  try {
    optim::detail::build_algorithm(algo, options, 0, optim::gait_problem(s, group, e));
  } catch (const std::invalid_argument& err) {
    throw ConfigError(d.source, 0, options.empty() ? kAlgo : "optimise.option", err.what());
  }
}

json command_task_input(const SweepDesign& d, const SweepRun& r) {
  if (d.command != "optimise") return nullptr;
  json params = json::object(), files = json::object();
  for (const auto& [k, v] : r.params) params[k] = v;
  files[r.params.at(kGroup)] = d.files.at(r.params.at(kGroup));
  return {{"params", params}, {"files", files}};
}

json run_command(const std::string& command, const Scenario& s, const json& input) {
  if (command == "assemble") return assemble_result(s);
  if (command == "gaits") return gaits_result(s);
  if (command == "optimise") return optimise_result(s, input);
  throw std::runtime_error("sweep task: unknown command '" + command + "'");
}

}  // namespace modloco::detail
