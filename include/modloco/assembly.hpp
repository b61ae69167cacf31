#pragma once
/// The self-assembly experiment (seed §1.2.3, §2.2.2): modules wander in the arena and dock.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "modloco/dock_graph.hpp"
#include "modloco/params.hpp"
#include "modloco/world.hpp"

namespace modloco {

/// the metrics at one instant
struct MetricsSample {
  double time = 0;  ///< s
  AssemblyMetrics metrics;
};

struct AssemblyRun {
  std::vector<MetricsSample> series;  ///< one sample every assembly.sample_interval, first at the start
  AssemblyMetrics final_metrics;
  bool exploded = false;
  std::string explosion;
};

/// a world with `assembly.modules` modules placed at random (stream "placement" of assembly.seed) at least
/// `assembly.min_spacing` apart, each with its own wandering stream ("wander", module id)
std::unique_ptr<World> make_assembly_world(const Scenario& s);

/// fraction of the arena covered: the arena split into rings of equal area, and each ring cut into cells of
/// about one module's footprint; the fraction of cells that some module's centre visited. A measure of how well
/// wandering spreads modules over the arena rather than along its wall.
class CoverageGrid {
 public:
  CoverageGrid(double arena_radius, double cell_size);
  void visit(double x, double y);
  double fraction() const;
  /// fraction of visits within `band` (m) of the wall
  double wall_fraction(double band) const;

 private:
  double radius_, cell_;
  int n_;
  std::vector<char> seen_;
  std::vector<double> r_of_visit_;
  std::size_t visits_ = 0;
};

/// run `world` until `until` (s), sampling the metrics; `progress` gets the fraction done. `on_step`, when
/// given, sees the world after every physics step (a trajectory Recorder); it must not change the world, and
/// the run takes the very same steps with it as without.
AssemblyRun run_assembly(World& world, double until, const std::function<void(double)>& progress = {},
                         const std::function<void(const World&)>& on_step = {});

}  // namespace modloco
