#pragma once
/// The state of a world at one instant, as values: what a world file holds (docs/world-format.md), what
/// World::state() gathers and World(scenario, state) scatters back, and the per-step readings the engine reports
/// (contacts, docking tests, overlaps). No engine type appears here; the engine seam (src/engine) and the World
/// share these structures.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "modloco/dock_graph.hpp"
#include "modloco/module.hpp"
#include "modloco/types.hpp"
#include "modloco/wander.hpp"

namespace modloco {

/// pose and velocities of one rigid body
struct BodyState {
  Pose pose;
  Vec3 linvel{0, 0, 0};  ///< m/s
  Vec3 angvel{0, 0, 0};  ///< rad/s
};

/// everything that changes in one module; a world file holds one per module
struct ModuleState {
  int id = 0;
  bool legs = true;                    ///< has wheel bodies
  Mode mode = Mode::wander;
  double mode_time = 0;                ///< time spent in the current mode (s)
  bool passive = true;                 ///< joint motors produce no torque
  std::array<double, 2> target{0, 0};  ///< joint motor targets, axis 1 (yaw) and 2 (pitch) (rad)
  std::array<double, 2> wheel_speed{0, 0};  ///< wheel motor speeds in mode 2, left and right (rad/s)
  std::array<BodyState, kParts> bodies;     ///< long, short, and the wheels when `legs`
  std::array<double, 2> joint_angle{0, 0};  ///< measured joint angles (rad); written for readers, recomputed on load
  WanderState wander;
};

/// a whole world at one instant
struct WorldState {
  double time = 0;              ///< simulated time (s)
  std::uint64_t steps = 0;      ///< physics steps taken
  std::uint64_t ode_seed = 0;   ///< the physics engine's own random state (quickstep reorders constraints)
  bool exploded = false;
  std::string explosion;        ///< why, when exploded
  std::vector<ModuleState> modules;
  std::vector<Dock> docks;
};

/// how many collisions were tested for docking and which test refused them
struct DockingStats {
  std::uint64_t tested = 0;
  std::uint64_t accepted = 0;
  std::uint64_t refused_face = 0;   ///< a contact on a side without a dock, or a face already used
  std::uint64_t refused_d = 0;
  std::uint64_t refused_l = 0;
  std::uint64_t refused_delta = 0;
};

/// contacts of the last step, for the honesty checks of locomotion
struct ContactStats {
  double max_depth = 0;       ///< deepest penetration of any contact (m)
  int ground_box_pairs = 0;   ///< box–ground or box–wall pairs in contact (wheels not counted)
  int solver_messages = 0;    ///< messages ODE's solver raised (e.g. "LCP internal error")
};

/// the deepest overlap of two bodies that are not docked (or of a body and the ground or wall), from a
/// collision pass over a world's current poses without a step
struct Overlap {
  double depth = 0;   ///< penetration depth (m); 0 when nothing overlaps
  int module = -1;    ///< the first body's module
  Part part = Part::long_part;
  int other = -1;     ///< the second body's module; -1 for the ground or the wall
  Part other_part = Part::long_part;
};

}  // namespace modloco
