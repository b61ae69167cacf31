// Validation of the fast physics model against the reference (docs/performance.md, "Validation").
//
//   modloco_validate_fast run --model reference|fast --setting S1 --first 0 --count 25 --out runs.jsonl
//       runs assemblies of the study (25 modules x 300 s unless --modules / --time say otherwise) and appends
//       one JSON line per run; runs already in the file are skipped, so an interrupted run resumes.
//   modloco_validate_fast analyse runs.jsonl [more.jsonl ...] [--markdown]
//       per setting and metric: mean and standard deviation of each model, the difference with its Welch 95 %
//       interval, Hedges' g, Welch's t test and the Mann-Whitney U test (normal approximation with ties), and
//       Holm's correction over all the tests of one kind; exits 1 when a corrected p is below --alpha (0.05).
//
// The two models use disjoint seeds (reference: 1, 2, ...; fast: 1000001, ...) so their samples are
// independent. bench/validate_fast.sh runs the whole design on two processes and then the analysis.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "modloco/assembly.hpp"
#include "modloco/config.hpp"
#include "stats/two_sample.hpp"
#include "validation_settings.hpp"

using namespace modloco;
using json = nlohmann::json;
using stats::Comparison;

namespace {

using bench::find_setting;
using bench::Setting;

constexpr std::uint64_t kFastSeedBase = 1000000;
const char* kMetrics[] = {"components", "mean_group_size", "connections_per_module"};

[[noreturn]] void usage() {
  std::fprintf(
      stderr,
      "usage: modloco_validate_fast run --model reference|fast --setting S1..S4 --first N --count N --out F\n"
      "                                 [--modules 25] [--time 300] [--set key=value ...]\n"
      "       modloco_validate_fast analyse FILE... [--markdown] [--alpha 0.05]\n");
  std::exit(2);
}

int run(int argc, char** argv) {
  std::string model, setting, out;
  long first = 0, count = 0;
  int modules = 25;
  double time = 300;
  std::vector<std::string> sets;
  using V = const std::string&;
  const bool ok = bench::read_flags(argc, argv, 2,
                                    {{"--model", [&](V v) { model = v; }},
                                     {"--setting", [&](V v) { setting = v; }},
                                     {"--first", [&](V v) { first = std::stol(v); }},
                                     {"--count", [&](V v) { count = std::stol(v); }},
                                     {"--out", [&](V v) { out = v; }},
                                     {"--modules", [&](V v) { modules = std::stoi(v); }},
                                     {"--time", [&](V v) { time = std::stod(v); }},
                                     {"--set", [&](V v) { sets.push_back(v); }}});
  if (!ok) usage();
  const Setting* st = find_setting(setting);
  if ((model != "reference" && model != "fast") || !st || out.empty() || count <= 0) usage();
  std::set<std::uint64_t> done;
  {
    std::ifstream in(out);
    std::string line;
    while (std::getline(in, line)) {
      try {
        const json j = json::parse(line);
        if (j.at("model") == model && j.at("setting") == setting && j.at("modules") == modules &&
            j.at("time") == time && j.value("sets", std::vector<std::string>{}) == sets)
          done.insert(j.at("seed").get<std::uint64_t>());
      } catch (const std::exception&) {
        // a line cut by an interruption: that run is redone
      }
    }
  }
  std::ofstream o(out, std::ios::app);
  for (long k = first; k < first + count; ++k) {
    const std::uint64_t seed = (model == "fast" ? kFastSeedBase : 0) + static_cast<std::uint64_t>(k) + 1;
    if (done.count(seed)) continue;
    const Scenario s = bench::validation_scenario(model, *st, modules, time, seed, sets);
    const std::clock_t c0 = std::clock();
    auto world = make_assembly_world(s);
    const AssemblyRun r = run_assembly(*world, s.assembly.time);
    const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
    const json row = {{"model", model},
                      {"setting", setting},
                      {"d_max_cm", st->d_max_cm},
                      {"l_max_cm", st->l_max_cm},
                      {"delta_max_deg", st->delta_max_deg},
                      {"modules", modules},
                      {"time", time},
                      {"seed", seed},
                      {"sets", sets},
                      {"components", r.final_metrics.components},
                      {"mean_group_size", r.final_metrics.mean_group_size},
                      {"connections_per_module", r.final_metrics.mean_connections_per_module},
                      {"docks", r.final_metrics.docks},
                      {"largest_group", r.final_metrics.largest_group},
                      {"exploded", r.exploded},
                      {"solver_messages", world->solver_messages()},
                      {"cpu_s", cpu}};
    o << row.dump() << "\n" << std::flush;
    std::printf("%s %s seed %llu: %d components, %.2f cpu s\n", model.c_str(), setting.c_str(),
                static_cast<unsigned long long>(seed), r.final_metrics.components, cpu);
    std::fflush(stdout);
  }
  return 0;
}

int analyse(int argc, char** argv) {
  bool markdown = false;
  double alpha = 0.05;
  std::vector<std::string> files;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--markdown")
      markdown = true;
    else if (a == "--alpha" && i + 1 < argc)
      alpha = std::stod(argv[++i]);
    else
      files.push_back(a);
  }
  if (files.empty()) usage();
  // (setting, metric, model) -> values; a seed counted once
  std::map<std::tuple<std::string, std::string, std::string>, std::vector<double>> values;
  std::map<std::pair<std::string, std::string>, double> cpu;
  std::map<std::pair<std::string, std::string>, int> exploded;
  std::set<std::tuple<std::string, std::string, std::uint64_t>> seen;
  std::map<std::string, std::vector<std::string>> model_sets;  // each model's --set list, one per analysis
  std::map<std::string, std::string> label;
  for (const std::string& file : files) {
    std::ifstream in(file);
    if (!in) {
      std::fprintf(stderr, "cannot read %s\n", file.c_str());
      return 2;
    }
    std::string line;
    while (std::getline(in, line)) {
      json j;
      try {
        j = json::parse(line);
      } catch (const std::exception&) {
        continue;
      }
      const std::string model = j.at("model"), setting = j.at("setting");
      const auto sets = j.value("sets", std::vector<std::string>{});
      if (const auto [it, fresh] = model_sets.emplace(model, sets); !fresh && it->second != sets) {
        std::fprintf(stderr, "%s: %s runs with different --set lists; analyse one variant at a time\n",
                     file.c_str(), model.c_str());
        return 2;
      }
      if (!seen.insert({model, setting, j.at("seed").get<std::uint64_t>()}).second) continue;
      for (const char* m : kMetrics) values[{setting, m, model}].push_back(j.at(m).get<double>());
      cpu[{setting, model}] += j.at("cpu_s").get<double>();
      exploded[{setting, model}] += j.at("exploded").get<bool>() ? 1 : 0;
      char buf[96];
      std::snprintf(buf, sizeof buf, "d_max %.2g cm, l_max %.2g cm, δ_max %.3g°",
                    j.at("d_max_cm").get<double>(), j.at("l_max_cm").get<double>(),
                    j.at("delta_max_deg").get<double>());
      label[setting] = buf;
    }
  }
  std::vector<Comparison> tests;
  std::vector<std::pair<std::string, std::string>> names;
  for (const auto& [setting, text] : label)
    for (const char* m : kMetrics) {
      const auto& r = values[{setting, m, "reference"}];
      const auto& f = values[{setting, m, "fast"}];
      if (r.size() < 2 || f.size() < 2) continue;
      tests.push_back(stats::compare(r, f));
      names.emplace_back(setting, m);
    }
  if (tests.empty()) {
    std::fprintf(stderr, "no setting has two runs of both models\n");
    return 2;
  }
  stats::holm(tests, &Comparison::p_welch, &Comparison::p_welch_holm);
  stats::holm(tests, &Comparison::p_mw, &Comparison::p_mw_holm);
  bool reject = false;
  if (markdown)
    std::printf(
        "| setting | metric | n ref / fast | reference mean ± sd | fast mean ± sd | fast − ref [95 %% CI] | "
        "Hedges g | Welch p (Holm) | Mann–Whitney p (Holm) |\n|---|---|---|---|---|---|---|---|---|\n");
  for (std::size_t i = 0; i < tests.size(); ++i) {
    const Comparison& t = tests[i];
    const std::string& setting = names[i].first;
    const std::string& metric = names[i].second;
    reject = reject || t.p_welch_holm < alpha || t.p_mw_holm < alpha;
    if (markdown)
      std::printf(
          "| %s (%s) | %s | %zu / %zu | %.3f ± %.3f | %.3f ± %.3f | %+.3f [%+.3f, %+.3f] | %+.2f | %.3f "
          "(%.2f) | "
          "%.3f (%.2f) |\n",
          setting.c_str(), label[setting].c_str(), metric.c_str(), t.n_ref, t.n_fast, t.m_ref, t.sd_ref,
          t.m_fast, t.sd_fast, t.diff, t.ci_lo, t.ci_hi, t.g, t.p_welch, t.p_welch_holm, t.p_mw, t.p_mw_holm);
    else
      std::printf(
          "%-3s %-23s n=%zu/%zu ref %.3f±%.3f fast %.3f±%.3f diff %+.3f [%+.3f,%+.3f] g=%+.2f "
          "welch p=%.3f holm %.3f  mw p=%.3f holm %.3f\n",
          setting.c_str(), metric.c_str(), t.n_ref, t.n_fast, t.m_ref, t.sd_ref, t.m_fast, t.sd_fast, t.diff,
          t.ci_lo, t.ci_hi, t.g, t.p_welch, t.p_welch_holm, t.p_mw, t.p_mw_holm);
  }
  std::printf("\n");
  for (const auto& [key, total] : cpu) {
    const auto n = values[{key.first, kMetrics[0], key.second}].size();
    std::printf("%s%s %s: %zu runs, %.2f cpu s per run, %d exploded%s\n", markdown ? "- " : "",
                key.first.c_str(), key.second.c_str(), n, total / static_cast<double>(n), exploded[key], "");
  }
  std::printf("%s%s at alpha %.2f (Holm over %zu tests of each kind)\n", markdown ? "\n" : "",
              reject ? "DIFFERENT: some metric differs" : "AGREE: no metric differs", alpha, tests.size());
  return reject ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) usage();
  const std::string cmd = argv[1];
  try {
    if (cmd == "run") return run(argc, argv);
    if (cmd == "analyse") return analyse(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "modloco_validate_fast: %s\n", e.what());
    return 2;
  }
  usage();
}
