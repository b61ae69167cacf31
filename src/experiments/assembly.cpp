// The assembly experiment: random placement, wandering, metric samples.
#include "modloco/assembly.hpp"

#include <cmath>
#include <stdexcept>

#include "modloco/config.hpp"
#include "modloco/rng.hpp"

namespace modloco {

std::unique_ptr<World> make_assembly_world(const Scenario& s) {
  if (s.world.engine != "ode")
    throw ConfigError("scenario", 0, "world.engine",
                      "\"" + s.world.engine + "\" runs only the locomotion of an assembled group (optimise, evaluate, "
                      "learn): assembly and wandering make docks while they run, and run on \"ode\"");
  auto world = std::make_unique<World>(s);
  Rng rng(derive_seed(s.assembly.seed, 0, "placement"));
  // keep the whole module (half its length plus the wheels) inside the wall
  const double margin = (s.module.long_length + s.module.short_length) / 2 + 0.01;
  const double r_max = s.world.arena_radius - margin;
  if (r_max <= 0) throw ConfigError("scenario", 0, "world.arena_radius", "too small for one module");
  std::vector<std::pair<double, double>> placed;
  for (int i = 0; i < s.assembly.modules; ++i) {
    double x = 0, y = 0;
    int tries = 0;
    for (;; ++tries) {
      if (tries > 100000)
        throw ConfigError("scenario", 0, "assembly.modules",
                          "could not place " + std::to_string(s.assembly.modules) +
                              " modules at assembly.min_spacing in the arena");
      // uniform in the disc
      const double r = r_max * std::sqrt(rng.uniform());
      const double a = 2 * kPi * rng.uniform();
      x = r * std::cos(a);
      y = r * std::sin(a);
      bool ok = true;
      for (const auto& [px, py] : placed) ok = ok && std::hypot(px - x, py - y) >= s.assembly.min_spacing;
      if (ok) break;
    }
    placed.emplace_back(x, y);
    const double yaw = 2 * kPi * rng.uniform();
    world->add_module(x, y, yaw, s.assembly.legs, Mode::wander, derive_seed(s.assembly.seed, i, "wander"));
  }
  return world;
}

CoverageGrid::CoverageGrid(double arena_radius, double cell_size)
    : radius_(arena_radius), cell_(cell_size), n_(std::max(1, static_cast<int>(std::ceil(2 * arena_radius / cell_size)))) {
  seen_.assign(static_cast<std::size_t>(n_) * n_, 0);
}

void CoverageGrid::visit(double x, double y) {
  ++visits_;
  const double r = std::hypot(x, y);
  const int i = std::clamp(static_cast<int>((x + radius_) / cell_), 0, n_ - 1);
  const int j = std::clamp(static_cast<int>((y + radius_) / cell_), 0, n_ - 1);
  seen_[static_cast<std::size_t>(i) * n_ + j] = 1;
  r_of_visit_.push_back(r);
}

double CoverageGrid::fraction() const {
  // only cells whose centre lies inside the arena count
  int inside = 0, hit = 0;
  for (int i = 0; i < n_; ++i)
    for (int j = 0; j < n_; ++j) {
      const double cx = -radius_ + (i + 0.5) * cell_, cy = -radius_ + (j + 0.5) * cell_;
      if (std::hypot(cx, cy) > radius_) continue;
      ++inside;
      hit += seen_[static_cast<std::size_t>(i) * n_ + j];
    }
  return inside ? static_cast<double>(hit) / inside : 0.0;
}

double CoverageGrid::wall_fraction(double band) const {
  if (r_of_visit_.empty()) return 0;
  std::size_t near = 0;
  for (double r : r_of_visit_) near += r > radius_ - band;
  return static_cast<double>(near) / r_of_visit_.size();
}

AssemblyRun run_assembly(World& world, double until, const std::function<void(double)>& progress,
                         const std::function<void(const World&)>& on_step) {
  AssemblyRun run;
  const Scenario& s = world.scenario();
  const double step = world.model().step;
  const int n = world.module_count();
  const double t0 = world.time();
  const auto per_sample = static_cast<std::uint64_t>(std::llround(s.assembly.sample_interval / step));
  run.series.push_back({world.time(), assembly_metrics(n, world.docks())});
  const auto end_step = static_cast<std::uint64_t>(std::llround(until / step));
  while (world.steps() < end_step && !world.exploded()) {
    const std::uint64_t next = std::min(end_step, (world.steps() / per_sample + 1) * per_sample);
    if (on_step) {
      // the loop of advance_to, one step at a time
      while (world.steps() < next && !world.exploded()) {
        world.step();
        on_step(world);
      }
    } else {
      world.advance_to(static_cast<double>(next) * step);
    }
    if (world.steps() % per_sample == 0 || world.steps() == end_step)
      run.series.push_back({world.time(), assembly_metrics(n, world.docks())});
    if (progress && until > t0) progress((world.time() - t0) / (until - t0));
  }
  run.final_metrics = assembly_metrics(n, world.docks());
  run.exploded = world.exploded();
  run.explosion = world.explosion();
  return run;
}

}  // namespace modloco
