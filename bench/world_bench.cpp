// Steps per second of modloco's World against a bare ODE loop stepping the identical scene, in the same run.
//
// The bare loop takes a second World built the same way and steps its ODE world directly: collision with plain
// contacts (same surface parameters), the same solver, nothing else — no controllers, wandering, docking tests,
// explosion checks or bookkeeping. Its motors keep the last commands they were given. The ratio
// modloco / bare is the price of everything modloco adds on top of the physics.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "modloco/assembly.hpp"
#include "modloco/world.hpp"
#include "physics/world_access.hpp"

using namespace modloco;

namespace {

// the contact handling of the bare loop: ODE's usual near callback
struct Bare {
  dWorldID world;
  dSpaceID space;
  dJointGroupID contacts = dJointGroupCreate(0);
  const Scenario* sc;
  std::vector<dContact> buf;

  Bare(World& w) : world(detail::WorldAccess::ode_world(w)), space(detail::WorldAccess::ode_space(w)), sc(&w.scenario()) {
    buf.resize(static_cast<std::size_t>(sc->world.max_contacts));
  }
  ~Bare() { dJointGroupDestroy(contacts); }

  static void near(void* data, dGeomID o1, dGeomID o2) {
    auto* self = static_cast<Bare*>(data);
    dBodyID b1 = dGeomGetBody(o1), b2 = dGeomGetBody(o2);
    if (b1 && b2 && dAreConnectedExcluding(b1, b2, dJointTypeContact)) return;
    const int n = dCollide(o1, o2, static_cast<int>(self->buf.size()), &self->buf[0].geom, sizeof(dContact));
    const bool wheel = dGeomGetClass(o1) == dCylinderClass || dGeomGetClass(o2) == dCylinderClass;
    for (int i = 0; i < n; ++i) {
      dContact& c = self->buf[i];
      c.surface.mode = dContactApprox1 | dContactSoftERP | dContactSoftCFM;
      c.surface.mu = wheel ? self->sc->world.mu_wheel : self->sc->world.mu_body;
      c.surface.soft_erp = self->sc->world.contact_erp;
      c.surface.soft_cfm = self->sc->world.contact_cfm;
      dJointAttach(dJointCreateContact(self->world, self->contacts, &c), b1, b2);
    }
  }

  void step() {
    dSpaceCollide(space, this, &Bare::near);
    if (sc->world.solver == "step") dWorldStep(world, sc->world.step);
    else dWorldQuickStep(world, sc->world.step);
    dJointGroupEmpty(contacts);
  }
};

// a chain of four modules without wheels, as a locomotion group: every joint holds a swinging target
std::unique_ptr<World> chain4(const std::string& solver) {
  Scenario s;
  s.world.solver = solver;
  auto w = std::make_unique<World>(s);
  for (int i = 0; i < 4; ++i) w->add_module(0.07 * i, 0, 0, false, Mode::external);
  for (int i = 0; i + 1 < 4; ++i) w->attach(i, Face::short_front, i + 1, Face::long_rear);
  for (int i = 0; i < 4; ++i) {
    w->set_passive(i, false);
    w->set_joint_target(i, 1, 0.4);
  }
  w->advance_to(0.5);
  return w;
}

// the assembly scene: 25 wandering modules in the 0.5 m arena, one simulated second in
std::unique_ptr<World> wander25(const std::string& solver) {
  Scenario s;
  s.world.solver = solver;
  s.assembly.modules = 25;
  s.assembly.seed = 1;
  auto w = make_assembly_world(s);
  w->advance_to(1.0);
  return w;
}

using Factory = std::unique_ptr<World> (*)(const std::string&);

void run_modloco(benchmark::State& state, Factory make, const std::string& solver) {
  auto w = make(solver);
  for (auto _ : state) w->step();
  state.counters["steps_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["bodies"] = w->body_count();
}

void run_bare(benchmark::State& state, Factory make, const std::string& solver) {
  auto w = make(solver);
  Bare bare(*w);
  for (auto _ : state) bare.step();
  state.counters["steps_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["bodies"] = w->body_count();
}

// a fixed number of steps from the same start, so both loops meet the same scene
constexpr int kChainSteps = 4000, kWanderSteps = 2000;
BENCHMARK_CAPTURE(run_modloco, chain4_step, chain4, std::string("step"))->Iterations(kChainSteps)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(run_bare, chain4_step, chain4, std::string("step"))->Iterations(kChainSteps)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(run_modloco, wander25_quickstep, wander25, std::string("quickstep"))->Iterations(kWanderSteps)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(run_bare, wander25_quickstep, wander25, std::string("quickstep"))->Iterations(kWanderSteps)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(run_modloco, wander25_step, wander25, std::string("step"))->Iterations(kWanderSteps)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(run_bare, wander25_step, wander25, std::string("step"))->Iterations(kWanderSteps)->Unit(benchmark::kMicrosecond);

// the console report, then one line per scene: modloco's time per step over the bare loop's
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      const std::string name = r.benchmark_name();
      const double per_step = r.GetAdjustedCPUTime();  // CPU time: other work on the machine matters less
      const auto slash = name.find('/');
      const std::string scene = name.substr(slash + 1, name.find('/', slash + 1) - slash - 1);
      (name.rfind("run_bare", 0) == 0 ? bare_ : ours_)[scene] = per_step;
    }
    ConsoleReporter::ReportRuns(runs);
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    std::printf("\n%-22s %14s %14s %8s %14s\n", "scene", "modloco cpu us", "bare cpu us", "ratio", "x real time");
    for (const auto& [scene, t] : ours_) {
      if (!bare_.count(scene)) continue;
      const double step_s = 0.001;  // both scenes use the default 1 ms step
      std::printf("%-22s %14.2f %14.2f %8.3f %14.1f\n", scene.c_str(), t, bare_[scene], t / bare_[scene],
                  step_s / (t * 1e-6));
    }
  }

 private:
  std::map<std::string, double> ours_, bare_;
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
