// Evaluations per core-hour of the two engines (docs/mujoco.md, "Throughput"): the same random harmonic genomes
// (fixed seed) on chain4 and chain8, each evaluated once on ODE and once on MuJoCo in one run, the finer-step re-runs
// off so that the engines' own cost is compared. CPU time of this process (std::clock).
//
//   ./build/bench/modloco_engine_bench [GENOMES] [KEY=VALUE ...]   (default 3 per group and engine)
//
// Each KEY=VALUE sets a scenario key for both engines, as --set does (e.g. world.mujoco_cone=pyramidal).
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>

#include "bench_inputs.hpp"
#include "modloco/config.hpp"
#include "modloco/locomotion.hpp"
#include "modloco/model.hpp"
#include "modloco/optim/gait_problem.hpp"
#include "modloco/rng.hpp"

using namespace modloco;

int main(int argc, char** argv) {
  const int genomes = argc > 1 ? std::atoi(argv[1]) : 3;
  if (!mujoco_available()) {
    std::fprintf(stderr, "engine_bench: this build has no MuJoCo (MODLOCO_MUJOCO)\n");
    return 2;
  }
  std::printf("group engine evaluations cpu_s sim_s evaluations_per_core_hour accepted\n");
  for (int n : {4, 8}) {
    Scenario s;
    s.locomotion.step_checks = 0;
    for (int a = 2; a < argc; ++a)
      if (!bench::set_key_value(s, argv[a])) {
        std::fprintf(stderr, "engine_bench: '%s' is not KEY=VALUE\n", argv[a]);
        return 2;
      }
    const WorldState group = optim::load_gait_group(
        std::string(MODLOCO_SOURCE_DIR) + "/data/groups/chain" + std::to_string(n) + ".json", s);
    const Wiring w = wire_group(static_cast<int>(group.modules.size()), group.docks);
    double cpu[2] = {0, 0};
    for (const char* engine : {"ode", "mujoco"}) {
      s.world.engine = engine;
      Rng rng(derive_seed(1, static_cast<std::uint64_t>(n), "engine_bench"));
      double sim = 0;
      int accepted = 0;
      const std::clock_t c0 = std::clock();
      for (int k = 0; k < genomes; ++k) {
        std::vector<double> genes(genome_size(w, Encoding::harmonic));
        for (double& g : genes) g = rng.uniform();
        const Evaluation ev = evaluate_genes(s, group, Encoding::harmonic, genes);
        sim += ev.sim_seconds;
        accepted += !ev.rejected;
      }
      const double c = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
      cpu[std::string(engine) == "mujoco"] = c;
      std::printf("chain%d %s %d %.2f %.1f %.0f %d\n", n, engine, genomes, c, sim, 3600.0 * genomes / c, accepted);
    }
    std::printf("chain%d mujoco/ode evaluations per core-hour: %.2f\n", n, cpu[0] / cpu[1]);
  }
  return 0;
}
