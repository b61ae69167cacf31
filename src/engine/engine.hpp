#pragma once
// The physics engine seam: what the World asks of a rigid-body backend. The World (src/world) runs the step loop,
// the controllers and the docking hook against this interface only; the ODE backend (src/engine/ode) is the one
// implementation. Nothing here names a backend's types, and nothing here knows of docking decisions, wandering or
// oscillators: the engine builds the bodies, applies the actuation, reports contacts and makes the joints it is
// asked for.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "modloco/model.hpp"
#include "modloco/module.hpp"
#include "modloco/types.hpp"
#include "modloco/state.hpp"

namespace modloco {

/// the boxes of two modules touching in this step's collision pass (lower module first), not docked to each other
struct ContactReport {
  int m1 = 0, p1 = 0;  ///< first module and its part (Part as int)
  int m2 = 0, p2 = 0;  ///< second module and its part
  Vec3 point{0, 0, 0}; ///< mean position of the pair's contact points (m)
  Vec3 normal{0, 0, 0};  ///< mean of the pair's contact normals, unit, pointing out of m1's part into m2's
};

/// one module's actuators for the next step
struct Actuation {
  std::array<double, 2> wheel{0, 0};   ///< wheel motor speeds, left and right (rad/s)
  bool passive = true;                 ///< joint motors produce no torque
  std::array<double, 2> target{0, 0};  ///< joint targets (rad); the motor runs velocity = kp (target - angle)
};

/// a backend: bodies, joints, contacts and integration of one world
class Engine {
 public:
  virtual ~Engine() = default;

  /// a module's bodies at its canonical pose (joint angles zero there); returns its index (0, 1, ...)
  virtual int add_module(bool legs) = 0;
  /// move a module's bodies rigidly from the canonical pose to `pose`
  virtual void place(int m, const Pose& pose) = 0;
  /// move every body of module m by `shift` (a rigid motion in the world frame)
  virtual void move(int m, const Pose& shift) = 0;
  virtual int module_count() const = 0;
  virtual bool legs(int m) const = 0;

  /// a part's state; a fast-model wheel without a body moves with the long part. Throws std::out_of_range
  /// for a module without wheels.
  virtual BodyState body(int m, Part p) const = 0;
  /// write the state of every part that exists (and of fast-model wheels) into `out`, quaternions exactly as last
  /// handed over (see canonicalise); parts that do not exist are left as they are
  virtual void saved_bodies(int m, std::array<BodyState, kParts>& out) const = 0;
  /// set the parts that exist from a saved state (a loader); remembered so saved_bodies() gives them back
  virtual void load_bodies(int m, const std::array<BodyState, kParts>& bodies) = 0;
  /// forget the remembered quaternions: the bodies are about to move
  virtual void moved() = 0;

  /// joint angle (rad) of axis 0 (yaw) or 1 (pitch)
  virtual double joint_angle(int m, int axis) const = 0;
  /// joint angle rate (rad/s)
  virtual double joint_rate(int m, int axis) const = 0;
  /// torque the joint motor put on the short part about the axis in the last step (N m)
  virtual double motor_torque(int m, int axis) const = 0;
  /// the wheel's measured speed (rad/s): the hinge rate, or the driven contacts' speed without wheel bodies
  virtual double wheel_rate(int m, int wheel) const = 0;
  /// the part touched the ground or wall / another module's box in the last collision pass
  virtual bool touches_ground(int m, Part p) const = 0;
  virtual bool touches_module(int m, Part p) const = 0;
  virtual void actuate(int m, const Actuation& a) = 0;
  /// the speed the wheel motor is driven at (rad/s)
  virtual double wheel_command(int m, int wheel) const = 0;

  /// the collision pass of a step: contact joints made, box contacts between modules reported in contacts()
  virtual void collide() = 0;
  virtual const std::vector<ContactReport>& contacts() const = 0;
  virtual const ContactStats& contact_stats() const = 0;
  virtual const std::vector<std::pair<int, int>>& touching() const = 0;
  /// integrate one step with the model's solver (and its fallback), then drop the step's contacts
  virtual void integrate() = 0;

  /// a dock joint between two faces, anchored at `anchor` (m), with the bodies where they are now
  virtual void add_dock(const Dock& d, const Vec3& anchor) = 0;
  /// a dock rebuilt from its recorded relative pose (a loader, canonicalise)
  virtual void restore_dock(const Dock& d) = 0;
  virtual const std::vector<Dock>& docks() const = 0;
  virtual bool face_used(int m, Face f) const = 0;
  /// fix a module's long part to the world
  virtual void pin(int m) = 0;
  /// gravity (m/s^2, world frame) from now on, instead of (0, 0, -world.gravity)
  virtual void set_gravity(const Vec3& g) = 0;
  /// multiply the mass and inertia of every body of module m by `factor`
  virtual void scale_mass(int m, double factor) = 0;
  /// a box fixed to the world, centred at `centre` with side lengths `size` (m), that counts as ground
  virtual void add_ground_box(const Vec3& centre, const Vec3& size) = 0;

  /// the first body that moves too fast or is not finite, as (module, why); nullopt when all are sound
  virtual std::optional<std::pair<int, std::string>> unsound_body() const = 0;
  /// settle the bits of the state so that saved_bodies() loads back to the same world (World::canonicalise)
  virtual void canonicalise() = 0;
  virtual Overlap deepest_overlap() const = 0;
  virtual int body_count() const = 0;
  virtual double module_mass(int m) const = 0;
  /// mass-weighted sum of the listed modules' body positions (kg m) and their mass (kg)
  virtual std::pair<Vec3, double> mass_moment(const std::vector<int>& modules) const = 0;

  /// the backend's own random state (quickstep's constraint order)
  virtual std::uint64_t random_state() const = 0;
  virtual void set_random_state(std::uint64_t s) = 0;
  virtual std::uint64_t solver_messages() const = 0;
  virtual std::uint64_t solver_fallbacks() const = 0;
};

/// how near the arena wall's inner faces (m) a part must come before a backend collides the wall's boxes at all;
/// farther, none can touch them (docs/performance.md, "The wall only within reach"). One rule for every backend.
inline constexpr double kWallReach = 0.5;

/// why a body's state flags the run exploded (not finite, faster than world.explode_speed, spinning faster than
/// world.explode_spin); empty when it is sound. One rule for every backend.
std::string unsound(const BodyState& s, const WorldParams& w);

/// the ODE backend (src/engine/ode)
std::unique_ptr<Engine> make_ode_engine(const Model& model);
/// the MuJoCo backend (src/engine/mujoco), for a group whose modules and docks all exist before its first step: it
/// compiles its model then and refuses modules and docks afterwards (docs/mujoco.md). Throws std::invalid_argument
/// when this build has no MuJoCo.
std::unique_ptr<Engine> make_mujoco_engine(const Model& model);
/// the MJCF text a MuJoCo engine's group compiles to (the engine must come from make_mujoco_engine)
std::string mujoco_model_xml(const Engine& engine);
/// the backend the model names (Model::engine)
std::unique_ptr<Engine> make_engine(const Model& model);

}  // namespace modloco
