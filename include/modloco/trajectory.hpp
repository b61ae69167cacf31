#pragma once
/// Trajectories: every body's pose at a fixed rate of simulated time, group membership and docking events,
/// for replay (modloco view). The file format is described in docs/viewer.md. A trajectory holds one or more
/// segments (an assembly, then a group's gait, ...), each recorded from its own World and played one after
/// the other.
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "modloco/dock_graph.hpp"
#include "modloco/module.hpp"
#include "modloco/params.hpp"
#include "modloco/types.hpp"

namespace modloco {

class World;

/// how a Recorder samples and how finely the file stores poses
struct RecordSettings {
  /// frames per second of simulated time: a frame every max(1, round(1 / (fps step))) steps
  double fps = 30;
  double pos_unit = 1e-5;          ///< position quantum in the file (m); 10 um, far below a pixel
  double quat_unit = 1.0 / 16384;  ///< quaternion component quantum in the file (1)
};

/// what a viewer needs to draw one module (m)
struct ModuleShape {
  double long_length = 0.04, short_length = 0.02, width = 0.02, height = 0.02;
  double wheel_radius = 0.012, wheel_width = 0.004;
};
ModuleShape module_shape(const ModuleParams& m);

/// one module of a segment, in the order of its bodies in a frame
struct TrajectoryModule {
  int id = 0;        ///< the id shown (by default its index in the World)
  bool legs = true;  ///< its frames carry the two wheels too
};

/// a dock that formed (or, should the physics ever break one, went away)
struct DockEvent {
  bool formed = true;       ///< false: an undocking
  double time = 0;          ///< simulated time it happened (s)
  std::uint32_t frame = 0;  ///< the first frame of the segment at or after it
  FaceRef a, b;             ///< module members are shown ids
  Vec3 where{0, 0, 0};      ///< world position of the dock: the centre of face a when seen (m)
};

/// group membership from `frame` on, until the next change
struct GroupChange {
  std::uint32_t frame = 0;
  std::vector<int> labels;  ///< per module of the segment: the smallest shown id in its group
};

struct TrajectorySegment {
  std::string name;  ///< "assembly", "gait", ...
  ModuleShape shape;
  double arena_radius = 0;  ///< inner radius of the circular wall (m); 0: no wall
  double wall_height = 0;   ///< m
  double step = 0.001;      ///< physics step (s)
  std::uint32_t steps_per_frame = 1;
  std::vector<TrajectoryModule> modules;
  std::vector<double> times;  ///< simulated time of each frame (s), non-decreasing
  /// per frame, per module, per body (long, short, then left and right wheel when it has legs):
  /// x y z (m), qw qx qy qz
  std::vector<float> poses;
  std::vector<DockEvent> events;
  std::vector<GroupChange> groups;  ///< the first at frame 0

  std::size_t frames() const { return times.size(); }
  /// bodies in one frame
  std::size_t bodies() const;
  /// index in `poses` of module m's (index in `modules`) part p at frame f
  std::size_t at(std::size_t f, std::size_t m, Part p) const;
};

struct Trajectory {
  std::string program;      ///< "modloco 0.1.0"
  std::string config_hash;  ///< of the scenario that made it, when known
  RecordSettings settings;
  std::vector<TrajectorySegment> segments;
  /// a learning run's record (docs/learning.md, "Replay"): JSON object text stored under the header's `learning`
  /// key, read back as it was; empty (the key absent) for every other trajectory
  std::string learning;
};

/// a file that is not a valid trajectory; what() says what is wrong and where
class TrajectoryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// the file form (docs/viewer.md); poses are rounded to the settings' quanta. Throws std::invalid_argument
/// for a trajectory that cannot be stored (inconsistent sizes, a non-finite value, a position beyond 2^30
/// quanta (10 km at 10 um)) or that decode_trajectory would refuse (the written file is read back to check).
std::string encode_trajectory(const Trajectory& t);
/// parse and validate a file's bytes; throws TrajectoryError naming the problem
Trajectory decode_trajectory(std::string_view bytes);

/// Samples Worlds while they run, reading them only: a run with a recorder takes the very same steps as one
/// without. Usage: begin(world, name), observe(world) after every physics step, end(world); begin again for
/// a next segment (another World, for instance the largest group rebuilt for locomotion); then encode().
class Recorder {
 public:
  /// throws std::invalid_argument for a non-positive or non-finite fps or quantum
  explicit Recorder(RecordSettings s = {}, std::string program = {}, std::string config_hash = {});

  /// start a segment on `w` and take its first frame. `ids` gives the id shown for each module of `w`
  /// (default: its index), so that a segment built from a group can keep the ids the group had.
  void begin(const World& w, std::string name, std::vector<int> ids = {});
  /// note dock changes and take a frame when one is due (every steps_per_frame steps since begin); call after
  /// each physics step of the world given to begin
  void observe(const World& w);
  /// take a last frame if the world moved since the previous one, and close the segment
  void end(const World& w);
  /// a per-step observer for run_assembly (it calls observe)
  std::function<void(const World&)> observer();

  bool recording() const { return world_ != nullptr; }
  const Trajectory& trajectory() const { return traj_; }
  std::string encode() const { return encode_trajectory(traj_); }

 private:
  void take(const World& w);
  void check_docks(const World& w);
  std::vector<int> labels(const World& w) const;

  Trajectory traj_;
  const World* world_ = nullptr;
  std::uint64_t start_steps_ = 0, last_frame_steps_ = 0;
  std::vector<Dock> seen_docks_;
};

}  // namespace modloco
