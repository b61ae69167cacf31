// Why the seed's phase encoding (GA-phase, seed §4.1.2) scores 0 on a group: the 10-cycle network pre-test of
// random phase genomes, as drawn and with their target phase differences made consistent (docs/locomotion.md,
// "ga-phase"). Not a test; about a second of CPU per 100 genomes.
//
//   modloco_phase_pretest [--group data/groups/chain4.json] [--genomes 100] [--seed 1] [--set key=value ...]
//                         [--full]
//
// Each genome's genes are uniform in [0, 1], as a GA's first population. Three variants of every genome, which
// differ only in the target phase differences phi_ij of the adaptive links:
//   drawn       the targets as drawn: independent for every link, so the loops of the oscillator graph (a
//               module's two oscillators and a neighbour's two form loops) ask for sums that cannot all hold;
//   consistent  phi_ij = theta_i - theta_j for a random phase theta per oscillator: every loop sums to zero;
//   in-phase    every phi_ij = 0.
// For each variant: how many the pre-test rejects and why, and the median and largest amplitude growth
// A / sqrt(E) and phase error (cycles) it measured. Only the pre-test and 10 ms of physics are run.
// "passed" means passed the pre-test; with --full, every genome that passed is then evaluated in full (about 3 CPU
// seconds each) and the outcomes and the best fitness are reported too.
// With --set locomotion.phase_genome=per_oscillator or tree (issue 19), whose targets close around every loop by
// construction, there is one variant only: the genome as drawn in that layout.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "modloco/config.hpp"
#include "modloco/cpg/oscillator.hpp"
#include "modloco/locomotion.hpp"
#include "modloco/optim/gait_problem.hpp"

using namespace modloco;

namespace {

[[noreturn]] void usage() {
  std::fprintf(stderr,
               "usage: modloco_phase_pretest [--group FILE] [--genomes N] [--seed S] [--set key=value ...] "
               "[--full]\n");
  std::exit(2);
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

}  // namespace

int main(int argc, char** argv) {
  std::string group_file = "data/groups/chain4.json";
  int genomes = 100;
  unsigned long seed = 1;
  bool full = false;
  Scenario s;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--full") {
      full = true;
      continue;
    }
    if (i + 1 >= argc) usage();
    const std::string v = argv[++i];
    if (a == "--group") {
      group_file = v;
    } else if (a == "--genomes") {
      genomes = std::stoi(v);
    } else if (a == "--seed") {
      seed = std::stoul(v);
    } else if (a == "--set") {
      const auto eq = v.find('=');
      if (eq == std::string::npos) usage();
      set_param(s, v.substr(0, eq), v.substr(eq + 1), "--set");
    } else {
      usage();
    }
  }
  const Scenario complete = s;
  // the pre-test as in every evaluation, then as little physics as the parameters allow
  s.locomotion.settle = 0;
  s.locomotion.transition = 0;
  s.locomotion.eval_time = 0.01;
  const WorldState group = optim::load_gait_group(group_file, s);
  const Wiring w = wire_group(static_cast<int>(group.modules.size()), group.docks);
  const PhaseGenome layout = parse_phase_genome(s.locomotion.phase_genome);
  const std::vector<std::size_t> blocks = genome_blocks(w, Encoding::phase, layout);
  const std::size_t links = layout == PhaseGenome::tree ? spanning_tree(w).size() : w.pairs.size();
  std::printf("%s: %d modules, %zu oscillators, %zu adaptive links (%zu independent loops), %zu genes (%s); "
              "%d genomes, seed %lu, link type %s, rule %s, amplitude_control %g\n",
              group_file.c_str(), w.modules, w.neighbours.size(), links, links - w.neighbours.size() + 1,
              blocks.back(), to_string(layout), genomes, seed, s.cpg.link_type.c_str(), s.cpg.adapt_rule.c_str(),
              s.cpg.amplitude_control);

  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0, 1);
  const std::vector<const char*> variants =
      layout == PhaseGenome::seed ? std::vector<const char*>{"drawn", "consistent", "in-phase"}
                                  : std::vector<const char*>{"drawn"};
  struct Tally {
    std::map<std::string, int> reasons;
    std::vector<double> growth, error;
    std::map<std::string, int> outcomes;  // --full: what the complete evaluation of a passed genome said
    double best = 0;
  };
  std::map<std::string, Tally> tally;
  for (int g = 0; g < genomes; ++g) {
    std::vector<double> genes(blocks.back());
    for (double& x : genes) x = uniform(rng);
    std::vector<double> theta(w.neighbours.size());
    for (double& t : theta) t = uniform(rng);
    for (const char* variant : variants) {
      std::vector<double> v = genes;
      // a module's block: E and x~ of its two oscillators, then the targets of the pairs it leads, in pair order
      // (the other layouts have nothing to make consistent)
      for (int m = 0; m < w.modules && layout == PhaseGenome::seed; ++m) {
        std::size_t pos = blocks[m] + 4;
        for (const auto& [i, j] : w.pairs) {
          if (i / 2 != m) continue;
          const std::string name = variant;
          // the decoder reads phi = gene - 1/2
          if (name == "consistent") v[pos] = cpg::wrap_cycles(theta[i] - theta[j]) + 0.5;
          if (name == "in-phase") v[pos] = 0.5;
          ++pos;
        }
      }
      const Evaluation ev = evaluate_genes(s, group, Encoding::phase, v);
      Tally& t = tally[variant];
      // the 10 ms of physics after the pre-test jump the joints to their oscillators (no transition): what it
      // rejects says nothing about the gait, so only the pre-test's verdicts count
      std::string reason = ev.rejected ? ev.reason.substr(0, ev.reason.find(':')) : "";
      if (reason == "diverged" && ev.pretest_peak >= 0) reason = "";  // after the pre-test
      if (reason != "saturated" && reason != "diverged") reason = "passed";
      ++t.reasons[reason];
      if (full && reason == "passed") {
        const Evaluation all = evaluate_genes(complete, group, Encoding::phase, v);
        ++t.outcomes[all.rejected ? all.reason.substr(0, all.reason.find(':')) : "accepted"];
        t.best = std::max(t.best, all.fitness);
      }
      if (ev.pretest_growth >= 0) t.growth.push_back(ev.pretest_growth);
      if (ev.pretest_phase_error >= 0) t.error.push_back(ev.pretest_phase_error);
    }
  }
  for (const char* variant : variants) {
    const Tally& t = tally[variant];
    std::printf("%-10s", variant);
    for (const auto& [reason, n] : t.reasons) std::printf("  %s %d", reason.c_str(), n);
    std::printf("  | growth A/sqrt(E): median %.2f, max %.2f | phase error (cycles): median %.3f, max %.3f\n",
                quantile(t.growth, 0.5), quantile(t.growth, 1), quantile(t.error, 0.5), quantile(t.error, 1));
    if (!full) continue;
    std::printf("%-10s  in full:", "");
    for (const auto& [outcome, n] : t.outcomes) std::printf("  %s %d", outcome.c_str(), n);
    std::printf("  | best fitness %.3f m\n", t.best);
  }
  return 0;
}
