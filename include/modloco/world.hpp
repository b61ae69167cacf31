#pragma once
/// A physical world of modules in a circular arena: the seed's World and Module classes (§5.1, §5.5).
/// The physics engine stays behind this header (src/engine: the seam; src/engine/ode: the ODE backend).
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "modloco/controller.hpp"
#include "modloco/dock_graph.hpp"
#include "modloco/model.hpp"
#include "modloco/module.hpp"
#include "modloco/params.hpp"
#include "modloco/types.hpp"
#include "modloco/state.hpp"
#include "modloco/wander.hpp"

namespace modloco {

class Engine;  // the physics backend behind a World (src/engine); not part of the public interface
class World;
namespace detail {
struct WorldAccess;  // the engine handles, for benchmarks that compare with a bare ODE loop (src/engine/ode)
const Engine& engine_of(const World& w);
}  // namespace detail

class World {
 public:
  /// an empty arena, running the scenario compiled (compile_model); throws std::invalid_argument as it does
  explicit World(const Scenario& s);
  /// a world restored from a state (see io/world_file.hpp); the state must already be validated
  World(const Scenario& s, const WorldState& state);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  /// add a module standing on the ground with its long part centred at (x, y) (m), heading `yaw` (rad);
  /// without legs no wheel body is created at all. Returns its id (0, 1, ...).
  int add_module(double x, double y, double yaw, bool legs, Mode mode = Mode::wander,
                 std::uint64_t wander_seed = 0);

  /// move module b rigidly so that its face fb lies flush against face fa of module a (centres together,
  /// normals opposed, b's part turned by `roll` (rad) about the normal), then dock the two faces as a collision
  /// would. For building groups by hand and for tests; throws std::invalid_argument if a face is taken.
  void attach(int a, Face fa, int b, Face fb, double roll = 0);
  /// fix a module's long part to the world (a test bench); cannot be saved in a world file
  void pin(int m);

  /// Changes of the world for perturbation experiments (docs/learning.md, "Perturbations"). None of them is
  /// saved in a world file: whoever loads one applies them again.
  /// gravity from now on (m/s^2, world frame), instead of (0, 0, -world.gravity): a tilt makes the flat ground a slope
  void set_gravity(const Vec3& g);
  /// module m's bodies get `factor` times their mass and inertia (1); throws std::invalid_argument unless
  /// 0 < factor < 100
  void scale_module_mass(int m, double factor);
  /// a box fixed to the world, centred at `centre` with side lengths `size` (m), colliding as the ground does
  /// (its contacts are ground contacts for the sensors and the honesty checks); reference model only
  /// (std::invalid_argument otherwise)
  void add_ground_box(const Vec3& centre, const Vec3& size);

  /// one physics step: controllers, collisions and docking, integration, explosion check. Does nothing once
  /// the world has exploded.
  void step();
  /// step until time() >= t
  void advance_to(double t);

  double time() const;
  std::uint64_t steps() const;
  int module_count() const;
  /// rigid bodies that exist in the physics engine, counted there (not from our own bookkeeping)
  int body_count() const;

  Mode mode(int m) const;
  /// as the seed's setMode; entering mode 2 keeps the current joint targets
  void set_mode(int m, Mode mode);
  /// joint angle (rad) of axis 0 (yaw, about the long part's z) or 1 (pitch, about the short part's y)
  double joint_angle(int m, int axis) const;
  /// joint motor target (rad), clamped to the joint limit; the motor runs velocity = kp (target - angle)
  void set_joint_target(int m, int axis, double angle);
  /// passive joints produce no torque and move freely
  void set_passive(int m, bool passive);
  /// wheel speed (rad/s) in mode 2; `wheel` 0 is left (+y), 1 right
  void set_wheel_speed(int m, int wheel, double speed);
  /// drive module m with `c` (shared: one controller may drive several modules) while it is in mode 2, external
  /// control; its commands replace the setters' above and stay in force like theirs. nullptr: the setters alone.
  /// docs/sensors.md
  void set_controller(int m, std::shared_ptr<Controller> c);
  /// the speed the wheel motor is currently driven at (rad/s), whatever the mode
  double wheel_command(int m, int wheel) const;

  BodyState body(int m, Part p) const;
  /// total mass of module m (kg), wheels included when present
  double module_mass(int m) const;
  /// centre of mass of the listed modules (all when empty) (m)
  Vec3 centre_of_mass(const std::vector<int>& modules = {}) const;
  /// world-frame centre and outward normal of a face
  void face_world(int m, Face f, Vec3& centre, Vec3& normal) const;

  const std::vector<Dock>& docks() const;
  const DockingStats& docking_stats() const;
  /// contacts found in the last step
  const ContactStats& contact_stats() const;
  /// a collision pass over the current poses, nothing stepped or changed: bodies that start inside each other
  /// (a world file whose modules overlap) are refused at load by it (world.max_start_depth)
  Overlap deepest_overlap() const;
  /// module pairs (lower id first) whose boxes touched in the last step, one entry per touching pair of parts;
  /// parts joined by a dock are not tested and not listed. For diagnostics (bench/fastbias_probe.cpp).
  const std::vector<std::pair<int, int>>& touching() const;
  /// solver messages since the world was made (counted, not printed)
  std::uint64_t solver_messages() const;
  /// steps the exact solver failed and quickstep redid (world.step_fallback), since the world was made
  std::uint64_t solver_fallbacks() const;
  bool exploded() const;
  const std::string& explosion() const;

  /// settle the state (quaternions change in the last bit at most, dock joints are rebuilt from their recorded
  /// poses) so that state() taken now loads back to the same bits and the loaded world continues exactly as this
  /// one. step() does it every world.canonical_interval; a second call without a step in between does nothing.
  void canonicalise();
  /// everything needed to continue the run elsewhere
  WorldState state() const;
  /// the scenario as given; the step, solver and contact constants the world actually runs are in model()
  const Scenario& scenario() const;
  /// the compiled scenario: effective step (s), solver, contact constants
  const Model& model() const;

 private:
  friend struct detail::WorldAccess;
  friend class Observation;
  friend const Engine& detail::engine_of(const World& w);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// empty when no two bodies of `w` overlap deeper than world.max_start_depth; else one sentence naming the bodies
/// and the depth, for a loader's error message
std::string start_overlap_problem(const World& w);

/// how far past module.joint_limit a saved joint target may lie (rad): a docked module holds the angle it docked
/// at, and the joint's stop lets it pass the limit slightly (the largest excess in 768 saved targets of assembly
/// runs on both solvers was 3.2e-4 rad; docs/world-format.md)
inline constexpr double kSavedTargetSlack = 0.01;

/// empty when every joint target of `st` lies within module.joint_limit of `s` plus kSavedTargetSlack; else one
/// sentence naming the module, the axis and the value, for a loader's error message. A target past the limit
/// would drive the joint into its stop, where it passes the limit and spins the module unflagged.
std::string start_target_problem(const WorldState& st, const Scenario& s);

}  // namespace modloco
