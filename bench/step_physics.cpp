// What the finer-step honesty check measures (docs/locomotion.md, "Which physics a finer step keeps"): the same
// random genomes of a reference group (fixed seed), and any gait files given, each run at the full step and
// re-run at h/2 and h/4 under both rules of locomotion.finer_springs:
//  - "stiffer": ERP and CFM kept as numbers, so every contact spring and joint correction doubles at each halving
//    (the check as it always was);
//  - "same": ERP and CFM recomputed so that the springs and dampers of the full step are kept (finer_step).
// Beside them a "twin" run at the full step with world.contact_cfm one part in 10^4 larger: a physics change far
// smaller than any halving, so a gait whose distance moves a lot there is chaotic rather than step-dependent.
// Options for the questions that follow from it (docs/locomotion.md, "How much a finer step moves a gait"):
//  --twin KEY=FACTOR   the twin multiplies another float key by FACTOR (a larger change of the same kind, or
//                      another property: a friction, a density): how large a change of the physics moves a gait
//                      as much as a halving of the step does;
//  --twin-set KEY=VALUE  the twin gives any key a value (e.g. world.engine=mujoco);
//  --twin-only         just the full step and the twin (the finer columns print as "-");
//  --rule stiffer|same only that rule's re-runs (the other's columns print as "-");
//  --base-halvings N   every run's base step is the scenario's halved N times with its springs and dampers kept
//                      (finer_step under "same"): does a finer base step, same physics, give step-free gaits?
//  --paths             a table of each run's path length and turning (centre of mass sampled once a second);
//  --around I --neighbours K --sigma S  K neighbours of random genome I instead of the genomes after it (every gene
//                      plus S times a normal draw, the harmonic phases wrapped, the other genes reflected into
//                      [0, 1], as the on-line random search draws them): does the verdict carry to neighbours?
// Every run has the finer-step re-runs off (locomotion.step_checks 0); the verdicts are worked out here with the
// check's own rule (each finer distance within locomotion.half_step_tolerance of the full-step one, for a gait
// whose full-step distance passes locomotion.half_step_min; a re-run that fires another check counts as 0).
//
//   ./build/bench/modloco_step_physics [--group FILE] [--genomes N] [--seed S] [--jobs J]
//                                      [--encoding harmonic|network] [--twin KEY=FACTOR | --twin-set KEY=VALUE]
//                                      [--twin-only] [--rule stiffer|same|both] [--base-halvings N] [--paths]
//                                      [--around I [--neighbours K] [--sigma S]] [--gaits FILE...] [KEY=VALUE ...]
// Each KEY=VALUE sets a scenario key for every run, as --set does (for instance softer contacts); a gait file's own
// config comes first and the keys after it.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include "bench_inputs.hpp"
#include "learn/harmonic_genes.hpp"
#include "modloco/cpg/oscillator.hpp"
#include "modloco/config.hpp"
#include "modloco/locomotion.hpp"
#include "modloco/model.hpp"
#include "modloco/optim/gait_problem.hpp"
#include "modloco/parallel.hpp"
#include "modloco/rng.hpp"

using namespace modloco;

namespace {

struct Candidate {
  std::string name;
  Scenario s;
  Encoding e = Encoding::harmonic;
  std::vector<double> genes;
};

// one candidate's runs: [0] full step, [1..2] stiffer h/2, h/4, [3..4] same h/2, h/4, [5] twin
constexpr int kRuns = 6;
struct Row {  // plain data: a worker process sends it back as its bytes
  double d[kRuns] = {};
  double path[kRuns] = {};  // path length of the centre of mass sampled once a second over the measurement (m)
  double turn[kRuns] = {};  // sum of |heading change| between successive one-second chords (rad)
  bool rejected[kRuns] = {};
  char reason[64] = {};  // of the full-step run, when it was rejected
};

double distance_of(const Evaluation& ev) { return ev.rejected ? 0 : ev.distance; }

// the twin's change: one float scenario key multiplied by a factor, or (--twin-set) any key given a value
struct Twin {
  std::string key = "world.contact_cfm";
  double factor = 1.0001;
  std::string value;  // --twin-set: the key's value (factor unused)
  void apply(Scenario& s) const {
    if (!value.empty()) return set_param(s, key, value, "--twin-set");
    char v[32];
    std::snprintf(v, sizeof v, "%.17g", std::strtod(get_param(s, key).c_str(), nullptr) * factor);
    set_param(s, key, v, "--twin");
  }
};

// what a row has: which of the finer-step re-runs (none with --twin-only, one rule's, or both), and the paths
struct Runs {
  bool rule[2] = {true, true};  // [0] stiffer, [1] same
  bool paths = false;           // --paths: each run observed for its path length and turning
  bool has(int k) const { return k == 0 || k == 5 || rule[(k - 1) / 2]; }
};

// --twin KEY=FACTOR (a positive factor) or --twin-set KEY=VALUE; false, with a message, when it is malformed
bool read_twin(const std::string& option, const std::string& kv, Twin& twin) {
  const auto eq = kv.find('=');
  const bool set = option == "--twin-set";
  if (eq == std::string::npos || eq + 1 == kv.size()) {
    std::fprintf(stderr, "step_physics: %s wants KEY=%s, not %s\n", option.c_str(), set ? "VALUE" : "FACTOR",
                 kv.c_str());
    return false;
  }
  twin = set ? Twin{kv.substr(0, eq), 1.0, kv.substr(eq + 1)}
             : Twin{kv.substr(0, eq), std::strtod(kv.c_str() + eq + 1, nullptr), {}};
  if (!set && !(twin.factor > 0)) {
    std::fprintf(stderr, "step_physics: --twin wants a positive factor, not %s\n", kv.c_str());
    return false;
  }
  return true;
}

// --rule stiffer|same|both: which rules' re-runs are made
bool read_rule(const std::string& r, Runs& runs) {
  if (r != "stiffer" && r != "same" && r != "both") {
    std::fprintf(stderr, "step_physics: --rule wants stiffer, same or both, not %s\n", r.c_str());
    return false;
  }
  runs.rule[0] = r != "same";
  runs.rule[1] = r != "stiffer";
  return true;
}

// the centre of mass once a second from the start of the measurement (after settle and transition): the path
// length and the turning of the one-second chords, to tell a distance lost to turning from one lost to speed
struct PathProbe : GaitObserver {
  double start = 0, dt = 0;
  std::vector<Vec3> at;
  explicit PathProbe(const Scenario& s) : start(s.locomotion.settle + s.locomotion.transition), dt(s.world.step) {}
  void step(const World& w) override {
    if (w.time() + dt / 2 >= start + static_cast<double>(at.size())) at.push_back(w.centre_of_mass());
  }
  void summarise(double& path, double& turn) const {
    path = turn = 0;
    double last = 0;
    for (std::size_t i = 1; i < at.size(); ++i) {
      const double dx = at[i][0] - at[i - 1][0], dy = at[i][1] - at[i - 1][1];
      path += std::hypot(dx, dy);
      const double heading = std::atan2(dy, dx);
      if (i > 1) turn += std::abs(cpg::wrap_angle(heading - last));
      last = heading;
    }
  }
};

Row run_candidate(const Candidate& c, const WorldState& group, const Twin& twin_change, const Runs& runs) {
  Row r;
  Scenario full = c.s;
  full.locomotion.step_checks = 0;
  auto run = [&](int k, const Scenario& s) {
    PathProbe probe(s);
    const Evaluation ev = evaluate_genes(s, group, c.e, c.genes, runs.paths ? &probe : nullptr);
    if (runs.paths) probe.summarise(r.path[k], r.turn[k]);
    r.d[k] = distance_of(ev);
    r.rejected[k] = ev.rejected;
    if (k == 0 && ev.rejected)
      std::snprintf(r.reason, sizeof r.reason, "%s", ev.reason.substr(0, ev.reason.find(':')).c_str());
  };
  run(0, full);
  if (r.rejected[0]) return r;
  for (int rule = 0; rule < 2; ++rule) {
    if (!runs.rule[rule]) continue;
    Scenario s = full;
    s.locomotion.finer_springs = rule == 0 ? "stiffer" : "same";
    for (int k = 1; k <= 2; ++k) {
      s = finer_step(s);
      run(rule * 2 + k, s);
    }
  }
  Scenario twin = full;
  twin_change.apply(twin);
  run(5, twin);
  return r;
}

// the check's rule: each finer distance within the tolerance of the full-step one
bool passes(const Row& r, int first, double tolerance) {
  for (int k = first; k < first + 2; ++k)
    if (r.rejected[k] || std::abs(r.d[k] - r.d[0]) / r.d[0] > tolerance) return false;
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  std::string group_file = std::string(MODLOCO_SOURCE_DIR) + "/data/groups/chain4.json";
  int genomes = 30;
  unsigned jobs = 2;
  std::uint64_t seed = 1;
  Encoding enc = Encoding::harmonic;
  std::vector<std::string> gaits, keys;
  Twin twin_change;
  Runs runs;
  int base_halvings = 0;
  int around = -1, neighbours = 20;
  double sigma = 0.1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&] { return bench::option_value("step_physics", i, argc, argv); };
    if (a == "--group") group_file = next();
    else if (a == "--genomes") genomes = std::atoi(next().c_str());
    else if (a == "--seed") seed = std::strtoull(next().c_str(), nullptr, 10);
    else if (a == "--jobs") jobs = static_cast<unsigned>(std::max(1, std::atoi(next().c_str())));
    else if (a == "--encoding") enc = parse_encoding(next());
    else if (a == "--gaits") gaits = bench::option_list(i, argc, argv);
    else if (a == "--base-halvings") base_halvings = std::max(0, std::atoi(next().c_str()));
    else if (a == "--paths") runs.paths = true;
    else if (a == "--around") around = std::atoi(next().c_str());
    else if (a == "--neighbours") neighbours = std::max(1, std::atoi(next().c_str()));
    else if (a == "--sigma") sigma = std::strtod(next().c_str(), nullptr);
    else if (a == "--twin" || a == "--twin-set") {
      if (!read_twin(a, next(), twin_change)) return 2;
    } else if (a == "--twin-only") runs.rule[0] = runs.rule[1] = false;
    else if (a == "--rule") {
      if (!read_rule(next(), runs)) return 2;
    }
    else if (a.find('=') != std::string::npos && a.rfind("--", 0) != 0)
      keys.push_back(a);
    else {
      std::fprintf(stderr, "step_physics: unknown argument %s\n", a.c_str());
      return 2;
    }
  }

  if (around >= 0 && enc != Encoding::harmonic) {
    std::fprintf(stderr, "step_physics: --around draws neighbours of harmonic genomes only\n");
    return 2;
  }
  Scenario base;
  auto apply_keys = [&](Scenario& s) {
    for (const std::string& kv : keys) bench::set_key_value(s, kv);
    const std::string rule = s.locomotion.finer_springs;
    s.locomotion.finer_springs = "same";
    for (int k = 0; k < base_halvings; ++k) s = finer_step(s);
    s.locomotion.finer_springs = rule;
    validate(s);
  };
  try {
    apply_keys(base);
    Scenario probe = base;  // a bad twin key or a factor that leaves its range is refused before any run
    twin_change.apply(probe);
    validate(probe);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "step_physics: %s\n", e.what());
    return 2;
  }
  const WorldState group = optim::load_gait_group(group_file, base);
  const Wiring w = wire_group(static_cast<int>(group.modules.size()), group.docks);
  std::vector<Candidate> cands;
  Rng rng(derive_seed(seed, group.modules.size(), "step_physics"));
  for (int k = 0; k < (around >= 0 ? around + 1 : genomes); ++k) {
    Candidate c{"random " + std::to_string(k), base, enc, std::vector<double>(genome_size(w, enc))};
    for (double& g : c.genes) g = rng.uniform();
    if (around < 0 || k == around) cands.push_back(std::move(c));
  }
  Rng near(derive_seed(seed, static_cast<std::uint64_t>(std::max(around, 0)), "step_physics-around"));
  for (int k = 0; around >= 0 && k < neighbours; ++k) {
    Candidate c = cands.front();
    c.name = "near " + std::to_string(around) + " #" + std::to_string(k);
    for (std::size_t g = 0; g < c.genes.size(); ++g)
      c.genes[g] = harmonic_genes::into_range(g, c.genes[g] + sigma * near.normal());
    cands.push_back(std::move(c));
  }
  for (const std::string& f : gaits) {
    bench::GaitFile g = bench::read_gait_file(f, Scenario{});
    apply_keys(g.s);
    cands.push_back({std::move(g.name), std::move(g.s), g.e, std::move(g.genes)});
  }

  // each candidate is independent and deterministic, so the rows do not depend on --jobs. ODE's per-thread state
  // rules out threads; modloco's task farm runs each candidate in a forked worker process (one task per candidate,
  // its index as input) and the row comes back as its bytes
  static_assert(std::is_trivially_copyable_v<Row>);
  std::vector<FarmTask> tasks;
  for (std::size_t i = 0; i < cands.size(); ++i) tasks.push_back({i, std::to_string(i)});
  const auto backend = make_process_backend(
      [&](const std::string& input) {
        const Row r = run_candidate(cands[std::stoul(input)], group, twin_change, runs);
        return std::string(reinterpret_cast<const char*>(&r), sizeof r);
      },
      jobs);
  std::vector<Row> rows(cands.size());
  const FarmOutcome outcome = run_farm(tasks, {backend.get()}, [&](const FarmResult& res) {
    std::memcpy(&rows[res.id], res.output.data(), sizeof(Row));
  });
  if (!outcome.lost.empty() || outcome.not_started > 0) {
    std::fprintf(stderr, "step_physics: a worker failed: %s\n",
                 outcome.lost.empty() ? "tasks not started" : outcome.lost.front().output.c_str());
    return 1;
  }

  const LocomotionParams& L = base.locomotion;
  std::printf("%-26s %9s %9s %9s %9s %9s %9s  %-9s %-9s %s\n", "gait", "d_h", "stiff_h2", "stiff_h4", "same_h2",
              "same_h4", "twin_h", "stiffer", "same", "twin_change");
  int checked = 0, pass_stiff = 0, pass_same = 0, chaotic = 0, both = 0;
  for (std::size_t i = 0; i < cands.size(); ++i) {
    const Row& r = rows[i];
    std::printf("%-26s %9.4f", cands[i].name.c_str(), r.d[0]);
    if (r.rejected[0]) {
      std::printf("  rejected at the full step (%s)\n", r.reason);
      continue;
    }
    for (int k = 1; k < kRuns; ++k) {
      if (!runs.has(k)) std::printf(" %9s", "-");
      else std::printf(" %9.4f", r.d[k]);
    }
    if (!(r.d[0] > L.half_step_min)) {
      std::printf("  (below half_step_min: not checked)\n");
      continue;
    }
    const bool a = passes(r, 1, L.half_step_tolerance), b = passes(r, 3, L.half_step_tolerance);
    const double twin = (r.d[5] - r.d[0]) / r.d[0];
    ++checked;
    pass_stiff += a;
    pass_same += b;
    both += a && b;
    chaotic += r.rejected[5] || std::abs(twin) > L.half_step_tolerance;
    auto verdict = [](bool run, bool pass) { return !run ? "-" : pass ? "accepted" : "rejected"; };
    std::printf("  %-9s %-9s %+.1f %%\n", verdict(runs.rule[0], a), verdict(runs.rule[1], b), 100 * twin);
  }
  if (runs.paths) {
    std::printf("\npath length (m) and turning (rad) of the centre of mass, sampled once a second\n%-26s", "gait");
    for (const char* n : {"h", "stiff_h2", "stiff_h4", "same_h2", "same_h4", "twin_h"}) std::printf(" %15s", n);
    std::printf("\n");
    for (std::size_t i = 0; i < cands.size(); ++i) {
      const Row& r = rows[i];
      if (r.rejected[0]) continue;
      std::printf("%-26s", cands[i].name.c_str());
      for (int k = 0; k < kRuns; ++k) {
        if (!runs.has(k)) std::printf(" %15s", "-");
        else std::printf(" %7.4f %7.2f", r.path[k], r.turn[k]);
      }
      std::printf("\n");
    }
  }
  std::printf("\nkeys:");
  for (const std::string& kv : keys) std::printf(" %s", kv.c_str());
  std::printf("%s\n", keys.empty() ? " (defaults)" : "");
  if (base_halvings > 0)
    std::printf("base step %g s: the keys' step halved %d times with its springs and dampers kept\n", base.world.step,
                base_halvings);
  if (around >= 0)
    std::printf("random %s genome %d of %s and %d neighbours of it (sigma %g)", to_string(enc), around,
                group_file.c_str(), neighbours, sigma);
  else
    std::printf("%d random %s genomes of %s", genomes, to_string(enc), group_file.c_str());
  std::printf(" and %zu gait files; %d passed half_step_min (%.2f m) at the full step\n", gaits.size(), checked,
              L.half_step_min);
  if (runs.rule[0] && runs.rule[1])
    std::printf("accepted by the step check, tolerance %.0f %%: stiffer %d, same %d, both %d\n",
                100 * L.half_step_tolerance, pass_stiff, pass_same, both);
  else if (runs.rule[0] || runs.rule[1])
    std::printf("accepted by the step check, tolerance %.0f %%: %s %d\n", 100 * L.half_step_tolerance,
                runs.rule[0] ? "stiffer" : "same", runs.rule[0] ? pass_stiff : pass_same);
  const std::string what = twin_change.key.substr(twin_change.key.find('.') + 1);
  if (twin_change.value.empty())
    std::printf("twin run (%s x %g) moved by more than the tolerance: %d of %d\n", what.c_str(), twin_change.factor,
                chaotic, checked);
  else
    std::printf("twin run (%s = %s) moved by more than the tolerance: %d of %d\n", what.c_str(),
                twin_change.value.c_str(), chaotic, checked);
  return 0;
}
