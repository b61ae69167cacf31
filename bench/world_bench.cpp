// Time per step of modloco's World against a bare ODE loop stepping the identical scene, in the same run, for
// the reference and the fast physics model (docs/performance.md).
//
// The bare loop takes a second World built the same way and steps its ODE world directly: collision with
// plain contacts (same surface parameters), the same solver and step, nothing else — no controllers,
// wandering, docking tests, explosion checks or bookkeeping. Its motors keep the last commands they were
// given; in the fast model the wheels' driven contacts keep the surface speeds they had, and the bare loop
// uses ODE's hash space for the modules and collides them with the arena space. The ratio modloco / bare is
// the price of everything modloco adds on top of the physics.
//
// Scenes: chains of 4 and 8 legless modules holding a bent pose (as locomotion runs a group: exact solver),
// built in code (chain4, chain8) and loaded from the shipped group files data/groups/chain4.json and, when
// it exists, data/groups/chain8.json (group_chain4, group_chain8: stood on the ground as `modloco optimise`
// stands them, in the locomotion scenario: exact solver, open ground, no docking), and the assembly scene of
// 25 wandering modules (wander25: the reference on quickstep, the fast model on its exact solver at 20 ms;
// wander25_quickstep: the first fast model, quickstep at 10 ms). A last benchmark, evaluate_chain4, times whole default evaluations of
// random harmonic gaits of the shipped 4-chain (what one evaluation of `modloco optimise` costs). The closing table gives, per scene and model,
// CPU time per step, the real-time factor (simulated seconds per CPU second, at the world's own step) and,
// for the assembly scene, the projected cost of one 25 x 300 s run of the docking study and runs per
// core-hour.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <filesystem>

#include "modloco/assembly.hpp"
#include "modloco/locomotion.hpp"
#include "modloco/optim/gait_problem.hpp"
#include "modloco/rng.hpp"
#include "modloco/world.hpp"
#include "engine/ode/world_access.hpp"

using namespace modloco;

namespace {

// the contact handling of the bare loop: ODE's usual near callback
struct Bare {
  dWorldID world;
  dSpaceID space, env;
  dJointGroupID contacts = dJointGroupCreate(0);
  const Scenario* sc;
  const Model* model;
  std::vector<dContact> buf;
  std::map<dGeomID, double>
      surface;  // fast model: wheel geom -> surface speed, as it was when the loop began

  explicit Bare(World& w)
      : world(detail::WorldAccess::ode_world(w)),
        space(detail::WorldAccess::ode_space(w)),
        env(detail::WorldAccess::env_space(w)),
        sc(&w.scenario()),
        model(&w.model()) {
    buf.resize(static_cast<std::size_t>(model->max_contacts));
    for (int i = 0; i < dSpaceGetNumGeoms(space); ++i) {
      dGeomID g = dSpaceGetGeom(space, i);
      if (dGeomGetClass(g) == dSphereClass) surface[g] = detail::WorldAccess::wheel_surface_speed(w, g);
    }
  }
  ~Bare() { dJointGroupDestroy(contacts); }

  static void near(void* data, dGeomID o1, dGeomID o2) {
    auto* self = static_cast<Bare*>(data);
    dBodyID b1 = dGeomGetBody(o1), b2 = dGeomGetBody(o2);
    if (b1 && b2 && dAreConnectedExcluding(b1, b2, dJointTypeContact)) return;
    const int n = dCollide(o1, o2, static_cast<int>(self->buf.size()), &self->buf[0].geom, sizeof(dContact));
    const int c1 = dGeomGetClass(o1), c2 = dGeomGetClass(o2);
    const bool wheel =
        c1 == dCylinderClass || c2 == dCylinderClass || c1 == dSphereClass || c2 == dSphereClass;
    const bool driven = c1 == dSphereClass || c2 == dSphereClass;
    for (int i = 0; i < n; ++i) {
      dContact& c = self->buf[i];
      c.surface.mode = dContactApprox1 | dContactSoftERP | dContactSoftCFM;
      c.surface.mu = wheel ? self->sc->world.mu_wheel : self->sc->world.mu_body;
      c.surface.soft_erp = self->sc->world.contact_erp;
      c.surface.soft_cfm = self->sc->world.contact_cfm;
      if (driven) {
        dGeomID g = c1 == dSphereClass ? o1 : o2;
        const double s = (g == o1 ? 1 : -1) * self->surface[g];
        const dReal* R = dBodyGetRotation(dGeomGetBody(g));
        const dReal heading[3] = {R[0], R[4], R[8]};  // the long part's x axis
        dVector3 d1, d2;
        dPlaneSpace(c.geom.normal, d1, d2);
        c.surface.mode |= dContactMotion1 | dContactMotion2;
        c.surface.motion1 = s * (heading[0] * d1[0] + heading[1] * d1[1] + heading[2] * d1[2]);
        c.surface.motion2 = s * (heading[0] * d2[0] + heading[1] * d2[1] + heading[2] * d2[2]);
      }
      dJointAttach(dJointCreateContact(self->world, self->contacts, &c), b1, b2);
    }
  }

  void step() {
    dSpaceCollide(space, this, &Bare::near);
    if (env)
      dSpaceCollide2(reinterpret_cast<dGeomID>(space), reinterpret_cast<dGeomID>(env), this, &Bare::near);
    if (model->solver == Solver::step)
      dWorldStep(world, model->step);
    else
      dWorldQuickStep(world, model->step);
    dJointGroupEmpty(contacts);
  }
};

// a chain of n modules without wheels, as a locomotion group on the exact solver: every joint holds a bent
// target
std::unique_ptr<World> chain(int n, const std::string& model) {
  Scenario s;
  s.world.model = model;
  s.world.solver = "step";
  auto w = std::make_unique<World>(s);
  for (int i = 0; i < n; ++i) w->add_module(0.07 * i, 0, 0, false, Mode::external);
  for (int i = 0; i + 1 < n; ++i) w->attach(i, Face::short_front, i + 1, Face::long_rear);
  for (int i = 0; i < n; ++i) {
    w->set_passive(i, false);
    w->set_joint_target(i, 1, 0.4);
  }
  w->advance_to(0.5);
  return w;
}
std::unique_ptr<World> chain4(const std::string& model) {
  return chain(4, model);
}
std::unique_ptr<World> chain8(const std::string& model) {
  return chain(8, model);
}

// a shipped group file, stood on the ground, in the scenario locomotion runs it in; every joint holds a
// bent target
std::string group_file(int n) {
  return std::string(MODLOCO_SOURCE_DIR) + "/data/groups/chain" + std::to_string(n) + ".json";
}
Scenario locomotion_scenario(const std::string& model) {
  Scenario s;
  s.world.model = model;
  s.world.solver = s.locomotion.solver;
  s.world.arena_radius = s.locomotion.arena_radius;
  s.dock.enabled = false;
  return s;
}
std::unique_ptr<World> group_chain(int n, const std::string& model) {
  const Scenario s = locomotion_scenario(model);
  auto w = std::make_unique<World>(s, optim::load_gait_group(group_file(n), s));
  for (int i = 0; i < w->module_count(); ++i) {
    w->set_passive(i, false);
    w->set_joint_target(i, 1, 0.4);
  }
  w->advance_to(0.5);
  return w;
}
std::unique_ptr<World> group_chain4(const std::string& model) {
  return group_chain(4, model);
}
std::unique_ptr<World> group_chain8(const std::string& model) {
  return group_chain(8, model);
}

// the assembly scene: 25 wandering modules in the 0.5 m arena, one simulated second in
std::unique_ptr<World> wander25_in(Scenario s) {
  s.assembly.modules = 25;
  s.assembly.seed = 1;
  auto w = make_assembly_world(s);
  w->advance_to(1.0);
  return w;
}
std::unique_ptr<World> wander25(const std::string& model) {
  Scenario s;
  s.world.model = model;
  return wander25_in(s);
}
// the same scene on the first fast model (world.fast_solver "quickstep", world.fast_step 10 ms), for comparison
std::unique_ptr<World> wander25_quickstep(const std::string& model) {
  Scenario s;
  s.world.model = model;
  s.world.fast_solver = "quickstep";
  s.world.fast_step = 0.01;
  return wander25_in(s);
}

using Factory = std::unique_ptr<World> (*)(const std::string&);

void counters(benchmark::State& state, World& w) {
  state.counters["steps_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["bodies"] = w.body_count();
  state.counters["step_ms"] = 1e3 * w.model().step;
}

void run_modloco(benchmark::State& state, Factory make, const std::string& model) {
  auto w = make(model);
  for (auto _ : state) w->step();
  counters(state, *w);
}

void run_bare(benchmark::State& state, Factory make, const std::string& model) {
  auto w = make(model);
  Bare bare(*w);
  for (auto _ : state) bare.step();
  counters(state, *w);
}

// a fixed number of steps from the same start, so both loops meet the same scene; the fast assembly scenes
// cover the same simulated time as the reference one (2 s)
constexpr int kChainSteps = 2000, kWanderSteps = 2000, kWanderFastSteps = 100, kWanderQuickstepSteps = 200;
#define MODLOCO_PAIR(scene, model, steps)                                     \
  BENCHMARK_CAPTURE(run_modloco, scene##_##model, scene, std::string(#model)) \
      ->Iterations(steps)                                                     \
      ->Unit(benchmark::kMicrosecond);                                        \
  BENCHMARK_CAPTURE(run_bare, scene##_##model, scene, std::string(#model))    \
      ->Iterations(steps)                                                     \
      ->Unit(benchmark::kMicrosecond)
MODLOCO_PAIR(chain4, reference, kChainSteps);
MODLOCO_PAIR(chain4, fast, kChainSteps);
MODLOCO_PAIR(chain8, reference, kChainSteps);
MODLOCO_PAIR(chain8, fast, kChainSteps);
MODLOCO_PAIR(group_chain4, reference, kChainSteps);
MODLOCO_PAIR(group_chain4, fast, kChainSteps);
MODLOCO_PAIR(wander25, reference, kWanderSteps);
MODLOCO_PAIR(wander25, fast, kWanderFastSteps);
MODLOCO_PAIR(wander25_quickstep, fast, kWanderQuickstepSteps);

// whole evaluations of `modloco optimise` on the shipped 4-chain with the default scenario: random harmonic
// genomes (a fixed stream), one per iteration; counters: simulated seconds per evaluation and the share rejected
void evaluate_chain4(benchmark::State& state) {
  const Scenario s;
  const WorldState group = optim::load_gait_group(group_file(4), s);
  const Wiring w = wire_group(static_cast<int>(group.modules.size()), group.docks);
  Rng rng(2026);
  double sim = 0, rejected = 0;
  for (auto _ : state) {
    std::vector<double> genes(genome_size(w, Encoding::harmonic));
    for (double& g : genes) g = rng.uniform();
    const Evaluation ev = evaluate_genes(s, group, Encoding::harmonic, genes);
    sim += ev.sim_seconds;
    rejected += ev.rejected ? 1 : 0;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["sim_s_per_eval"] = sim / n;
  state.counters["rejected_share"] = rejected / n;
}
BENCHMARK(evaluate_chain4)->Iterations(8)->Unit(benchmark::kMillisecond);

// the start-up check of a loaded world, start_overlap_problem (issue 22 item 8): n modules stacked in one place
// (refused) and n modules on a grid 6 cm apart (accepted); time per check, which should grow about linearly in n
void start_check(benchmark::State& state, bool stacked) {
  Scenario s;
  s.world.arena_radius = 20;
  World w(s);
  const int n = static_cast<int>(state.range(0));
  const int side = static_cast<int>(std::ceil(std::sqrt(n)));
  for (int i = 0; i < n; ++i) {
    const double x = stacked ? 1e-5 * i : 0.06 * (i % side) - 3;
    const double y = stacked ? 0 : 0.06 * (i / side) - 3;
    w.add_module(x, y, 0, true, Mode::wander, static_cast<std::uint64_t>(i));
  }
  bool refused = false;
  for (auto _ : state) refused = !start_overlap_problem(w).empty();
  if (refused != stacked) state.SkipWithError("the check did not give the expected verdict");
}
BENCHMARK_CAPTURE(start_check, stacked, true)->RangeMultiplier(4)->Range(1000, 16000)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(start_check, grid, false)->RangeMultiplier(4)->Range(1000, 16000)->Unit(benchmark::kMillisecond);

// the console report, then one line per scene: CPU per step, real-time factor, modloco over the bare loop
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    // with --benchmark_repetitions the median of the repetitions, otherwise the single run
    for (const Run& r : runs) {
      const bool median = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
      if (!median && r.run_type != Run::RT_Iteration) continue;
      if (r.run_name.function_name == "evaluate_chain4") {
        eval_ = r;
        have_eval_ = true;
        continue;
      }
      const std::string name = r.run_name.function_name + "/" + r.run_name.args;
      const auto slash = name.find('/');
      const std::string scene = name.substr(slash + 1, name.find('/', slash + 1) - slash - 1);
      Row& row = rows_[scene];
      const bool bare = name.rfind("run_bare", 0) == 0;
      if (!median && (bare ? row.bare_median : row.ours_median)) continue;
      (bare ? row.bare : row.ours) = r.GetAdjustedCPUTime();  // CPU time (us)
      (bare ? row.bare_median : row.ours_median) = median;
      if (r.counters.count("step_ms")) row.step_s = r.counters.at("step_ms") * 1e-3;
    }
    ConsoleReporter::ReportRuns(runs);
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    std::printf("\n%-20s %7s %10s %10s %7s %10s %10s %12s %10s\n", "scene", "step ms", "cpu us", "bare us",
                "ratio", "x realtime", "bare x rt", "cpu s / run", "runs/core-h");
    for (const auto& [scene, r] : rows_) {
      const double rt = r.step_s / (r.ours * 1e-6), bare_rt = r.step_s / (r.bare * 1e-6);
      std::printf("%-20s %7.1f %10.1f %10.1f %7.3f %10.1f %10.1f", scene.c_str(), r.step_s * 1e3, r.ours,
                  r.bare, r.ours / r.bare, rt, bare_rt);
      if (scene.rfind("wander25", 0) == 0) {
        const double run_s = 300 / rt;  // one run of the docking study: 25 modules x 300 s
        std::printf(" %12.2f %10.0f", run_s, 3600 / run_s);
      }
      std::printf("\n");
    }
    if (have_eval_) {
      const double ms = eval_.GetAdjustedCPUTime();  // CPU ms per evaluation
      std::printf("\nevaluate_chain4: %.0f CPU ms per default evaluation (%.1f simulated s each, %.0f%% rejected): "
                  "%.0f evaluations per core-hour\n",
                  ms, eval_.counters.at("sim_s_per_eval").value, 100 * eval_.counters.at("rejected_share").value,
                  3.6e6 / ms);
    }
  }

 private:
  Run eval_;
  bool have_eval_ = false;
  struct Row {
    double ours = 0, bare = 0, step_s = 0.001;
    bool ours_median = false, bare_median = false;
  };
  std::map<std::string, Row> rows_;
};

}  // namespace

int main(int argc, char** argv) {
  // the 8-module group file is another engineer's; without it the 8-chain is the one built in code
  if (std::filesystem::exists(group_file(8))) {
    benchmark::RegisterBenchmark("run_modloco/group_chain8_reference", run_modloco, group_chain8,
                                 std::string("reference"))
        ->Iterations(kChainSteps)
        ->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark("run_bare/group_chain8_reference", run_bare, group_chain8, std::string("reference"))
        ->Iterations(kChainSteps)
        ->Unit(benchmark::kMicrosecond);
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
