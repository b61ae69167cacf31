// The assembly experiment end to end: determinism, docks in a 25-module run, and how wandering covers the arena.
#include <gtest/gtest.h>

#include <cmath>

#include "modloco/assembly.hpp"
#include "modloco/config.hpp"
#include "modloco/results.hpp"
#include "modloco/rng.hpp"
#include "modloco/world_file.hpp"

using namespace modloco;

namespace {
std::uint64_t text_hash(const std::string& s) { return fnv1a(s); }
}  // namespace

TEST(Assembly, SameSeedGivesIdenticalFiles) {
  Scenario s;
  s.assembly.modules = 8;
  s.world.arena_radius = 0.18;  // a crowded arena, so that docking happens within the run
  s.assembly.seed = 11;
  std::uint64_t world_hash[2], metrics_hash[2];
  std::size_t docks = 0;
  for (int k = 0; k < 2; ++k) {
    auto w = make_assembly_world(s);
    const AssemblyRun r = run_assembly(*w, 6.0);
    w->canonicalise();
    world_hash[k] = text_hash(world_to_text(w->state(), config_hash(s)));
    metrics_hash[k] = text_hash(assembly_metrics_json(s, *w, r));
    docks = w->docks().size();
  }
  ASSERT_GE(docks, 1u) << "the scene no longer docks: choose one that does, so docking is covered";
  EXPECT_EQ(world_hash[0], world_hash[1]);
  EXPECT_EQ(metrics_hash[0], metrics_hash[1]);
  // and a different seed gives a different run
  s.assembly.seed = 12;
  auto w = make_assembly_world(s);
  run_assembly(*w, 6.0);
  w->canonicalise();
  EXPECT_NE(text_hash(world_to_text(w->state(), config_hash(s))), world_hash[0]);
}

// the default scene, shortened: 25 modules in the 0.5 m arena (see docs/model.md for the time chosen)
TEST(Assembly, TwentyFiveModulesMakeDocksAndGroups) {
  Scenario s;
  s.assembly.modules = 25;
  s.assembly.seed = 1;
  auto w = make_assembly_world(s);
  const AssemblyRun r = run_assembly(*w, 60.0);
  RecordProperty("docks", r.final_metrics.docks);
  ASSERT_FALSE(r.exploded) << r.explosion;
  EXPECT_GE(r.final_metrics.docks, 1);
  EXPECT_LT(r.final_metrics.components, 25);
  EXPECT_EQ(r.final_metrics.components + r.final_metrics.docks, 25)  // the dock graph is a forest
      << "a dock closed a loop";
  // metrics are sampled over time, starting with 25 singletons
  ASSERT_GE(r.series.size(), 2u);
  EXPECT_EQ(r.series.front().metrics.components, 25);
  EXPECT_EQ(r.series.back().metrics.components, r.final_metrics.components);
  // every docked module has stopped its wheels
  for (const Dock& d : w->docks())
    for (int m : {d.a.module, d.b.module}) {
      EXPECT_NE(w->mode(m), Mode::wander) << "module " << m;
      EXPECT_EQ(w->wheel_command(m, 0), 0.0);
      EXPECT_EQ(w->wheel_command(m, 1), 0.0);
    }
}

// Wandering should spread modules over the arena, not park them along the wall. Measure: the share of samples
// (module centres, every 0.1 s) in the outer band of the arena one module length wide, against that band's share
// of the area; and the share of equal-area cells visited.
TEST(Assembly, WanderingCoversTheArenaRatherThanTheWall) {
  Scenario s;
  s.assembly.modules = 10;
  s.assembly.seed = 3;
  s.dock.enabled = false;  // free wanderers only
  auto w = make_assembly_world(s);
  const double R = s.world.arena_radius;
  CoverageGrid grid(R, 0.05);
  const double band = s.module.long_length + s.module.short_length;  // 6 cm
  for (int k = 1; k <= 900; ++k) {  // 90 s, a sample every 0.1 s
    const double t = 0.1 * k;
    w->advance_to(t);
    for (int m = 0; m < w->module_count(); ++m) {
      const Vec3 p = w->body(m, Part::long_part).pose.pos;
      grid.visit(p[0], p[1]);
    }
  }
  ASSERT_FALSE(w->exploded()) << w->explosion();
  const double band_area = 1 - std::pow((R - band) / R, 2);  // 0.23 for the defaults
  const double wall_share = grid.wall_fraction(band);
  RecordProperty("wall_share", std::to_string(wall_share));
  RecordProperty("coverage", std::to_string(grid.fraction()));
  // a module that sticks to the wall spends nearly all its time in the band; a uniform spread spends band_area
  EXPECT_LT(wall_share, 2 * band_area) << "band area share " << band_area;
  EXPECT_GT(grid.fraction(), 0.5);
}
