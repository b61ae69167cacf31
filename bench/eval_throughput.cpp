// Honest evaluations per core-hour on ODE, today's way against the cheaper one (docs/performance.md, "Evaluations
// per core-hour"): the same random genomes (fixed seed) of a reference group, each evaluated twice in one run,
//  - "old": every module geom collided with the wall's 72 boxes in every step (as before 2026-12-21) and the
//    finer-step re-runs for every gait whose distance passes locomotion.half_step_min
//    (locomotion.step_check_policy = "every");
//  - "new": the wall collided only within reach of a module, and the re-runs only for a gait that beats the best
//    fitness found before its batch (step_check_policy = "best", batches of --batch genomes in the order drawn).
// Then the shipped gaits (--gaits FILE...) are appended to the validation sequence as one more batch each. Every
// row says both verdicts; a row whose verdicts differ is marked, and the full-step distances of the two must be
// the same double (the wall change may not move a bit). CPU time of this process per evaluation.
//
//   ./build/bench/modloco_eval_throughput [--group FILE] [--genomes N] [--batch B] [--seed S]
//                                         [--encoding harmonic|network] [--gaits FILE...] [--stop-on-reject]
// --stop-on-reject adds a third pass, "stop": "new" with locomotion.stop_on_reject, whose verdicts and fitnesses
// must equal new's (and its distances too, except for a run ended before its distance was measured).
#include <time.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench_inputs.hpp"
#include "engine/ode/wall_switch.hpp"
#include "modloco/config.hpp"
#include "modloco/files.hpp"
#include "modloco/locomotion.hpp"
#include "modloco/optim/gait_problem.hpp"
#include "modloco/rng.hpp"

using namespace modloco;

namespace {

double cpu_now() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

struct Candidate {
  std::string name;
  Scenario s;
  Encoding e = Encoding::harmonic;
  std::vector<double> genes;
  bool batch_start = false;  // a new batch starts here (the bar is the best before it)
};

struct Outcome {
  Evaluation ev;
  double cpu = 0;
};

// accepted, rejected, or accepted without the finer-step re-runs
std::string verdict(const Evaluation& ev) {
  if (ev.rejected) return "rejected (" + ev.reason.substr(0, ev.reason.find(':')) + ")";
  return ev.step_check_skipped ? "unchecked" : "accepted";
}

}  // namespace

int main(int argc, char** argv) {
  std::string group_file = std::string(MODLOCO_SOURCE_DIR) + "/data/groups/chain4.json";
  int genomes = 20, batch = 1;
  std::uint64_t seed = 1;
  Encoding enc = Encoding::harmonic;
  std::vector<std::string> gaits;
  bool with_stop = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&] { return bench::option_value("eval_throughput", i, argc, argv); };
    if (a == "--group") group_file = next();
    else if (a == "--genomes") genomes = std::atoi(next().c_str());
    else if (a == "--batch") batch = std::max(1, std::atoi(next().c_str()));
    else if (a == "--seed") seed = std::strtoull(next().c_str(), nullptr, 10);
    else if (a == "--encoding") enc = parse_encoding(next());
    else if (a == "--stop-on-reject") with_stop = true;
    else if (a == "--gaits") gaits = bench::option_list(i, argc, argv);
    else {
      std::fprintf(stderr, "eval_throughput: unknown argument %s\n", a.c_str());
      return 2;
    }
  }

  const Scenario base;
  const WorldState group = optim::load_gait_group(group_file, base);
  const Wiring w = wire_group(static_cast<int>(group.modules.size()), group.docks);
  std::vector<Candidate> cands;
  Rng rng(derive_seed(seed, group.modules.size(), "eval_throughput"));
  for (int k = 0; k < genomes; ++k) {
    Candidate c;
    c.name = "random " + std::to_string(k);
    c.s = base;
    c.e = enc;
    c.genes.resize(genome_size(w, enc));
    for (double& g : c.genes) g = rng.uniform();
    c.batch_start = k % batch == 0;
    cands.push_back(std::move(c));
  }
  const std::size_t random_count = cands.size();
  for (const std::string& f : gaits) {
    bench::GaitFile g = bench::read_gait_file(f, base);
    cands.push_back({std::move(g.name), std::move(g.s), g.e, std::move(g.genes), true});
  }

  // old: the wall in every step, every gait checked
  detail::set_walls_always_collided(true);
  std::vector<Outcome> old_runs;
  for (const Candidate& c : cands) {
    const double t0 = cpu_now();
    Outcome o{evaluate_genes(c.s, group, c.e, c.genes), 0};
    o.cpu = cpu_now() - t0;
    old_runs.push_back(std::move(o));
  }
  // new: the wall within reach only, the re-runs only above the best before the batch; "stop": the same, with
  // locomotion.stop_on_reject (a run ends at the first step after which an honesty check has fired)
  detail::set_walls_always_collided(false);
  auto best_pass = [&](bool stop) {
    std::vector<Outcome> runs;
    double best = -std::numeric_limits<double>::infinity(), bar = best;
    for (const Candidate& c : cands) {
      if (c.batch_start) bar = best;
      Scenario s = c.s;
      s.locomotion.stop_on_reject = stop;
      const double t0 = cpu_now();
      Outcome o{evaluate_genes_for_best(s, group, c.e, c.genes, bar), 0};
      o.cpu = cpu_now() - t0;
      best = std::max(best, o.ev.fitness);
      runs.push_back(std::move(o));
    }
    return runs;
  };
  const std::vector<Outcome> new_runs = best_pass(false);
  const std::vector<Outcome> stop_runs = with_stop ? best_pass(true) : std::vector<Outcome>{};

  std::printf("%-26s %10s %10s %-34s %-34s %8s %8s", "gait", "old_m", "new_m", "old_verdict", "new_verdict",
              "old_cpu", "new_cpu");
  if (with_stop) std::printf(" %8s %8s %8s", "stop_cpu", "new_sim", "stop_sim");
  std::printf("\n");
  double cpu_old = 0, cpu_new = 0, cpu_stop = 0, sim_old = 0, sim_new = 0, sim_stop = 0;
  int differ = 0, moved = 0, stop_differ = 0, stopped = 0, shortened = 0;
  for (std::size_t i = 0; i < cands.size(); ++i) {
    const Evaluation& a = old_runs[i].ev;
    const Evaluation& b = new_runs[i].ev;
    const bool same = a.rejected == b.rejected;  // "unchecked" counts as accepted
    differ += !same;
    moved += a.distance != b.distance;  // the full-step run must be the same double
    bool stop_same = true;
    if (with_stop) {
      const Evaluation& c = stop_runs[i].ev;
      // the same verdict and fitness as "new"; the same distance unless the run was ended before it was measured
      stop_same = c.rejected == b.rejected && c.fitness == b.fitness && c.step_check_skipped == b.step_check_skipped &&
                  (c.stopped_early || c.distance == b.distance);
      stop_differ += !stop_same;
      stopped += c.stopped_early;
      shortened += c.sim_seconds < b.sim_seconds;
    }
    if (i < random_count) {
      cpu_old += old_runs[i].cpu;
      cpu_new += new_runs[i].cpu;
      sim_old += a.sim_seconds;
      sim_new += b.sim_seconds;
      if (with_stop) {
        cpu_stop += stop_runs[i].cpu;
        sim_stop += stop_runs[i].ev.sim_seconds;
      }
    }
    std::printf("%-26s %10.6f %10.6f %-34s %-34s %8.2f %8.2f", cands[i].name.c_str(), a.distance, b.distance,
                verdict(a).c_str(), verdict(b).c_str(), old_runs[i].cpu, new_runs[i].cpu);
    if (with_stop)
      std::printf(" %8.2f %8.2f %8.2f%s", stop_runs[i].cpu, b.sim_seconds, stop_runs[i].ev.sim_seconds,
                  stop_runs[i].ev.stopped_early ? " stopped" : "");
    std::printf("%s%s\n", same ? "" : "  <- verdicts differ", stop_same ? "" : "  <- stop differs from new");
  }
  const double n = static_cast<double>(random_count);
  std::printf("\n%zu random %s genomes of %s, batches of %d (new: the bar is the best before each batch)\n",
              random_count, to_string(enc), group_file.c_str(), batch);
  std::printf("old: %.1f CPU s, %.0f simulated s, %.0f evaluations per core-hour\n", cpu_old, sim_old,
              3600 * n / cpu_old);
  std::printf("new: %.1f CPU s, %.0f simulated s, %.0f evaluations per core-hour\n", cpu_new, sim_new,
              3600 * n / cpu_new);
  std::printf("ratio new/old evaluations per core-hour: %.2f\n", cpu_old / cpu_new);
  if (with_stop) {
    std::printf("stop: %.1f CPU s, %.0f simulated s, %.0f evaluations per core-hour\n", cpu_stop, sim_stop,
                3600 * n / cpu_stop);
    std::printf("ratio stop/old evaluations per core-hour: %.2f\n", cpu_old / cpu_stop);
    std::printf("stop: %d of %zu evaluations ended early, %d cost fewer simulated seconds than in new (re-runs "
                "included); rows whose verdict, fitness or measured distance differ from new: %d\n",
                stopped, cands.size(), shortened, stop_differ);
  }
  std::printf("verdicts that differ (all rows): %d of %zu; full-step distances that moved: %d\n", differ, cands.size(),
              moved);
  return moved || stop_differ ? 1 : 0;
}
