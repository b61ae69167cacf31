#pragma once
/// Controllers and observations: what a module senses each control step and the commands it is given back.
/// A controller sees one module at a time through an Observation and writes Controls; the World calls it once per
/// physics step for each module it drives, in module order, before the collision pass. docs/sensors.md gives the
/// sensor model (units, rates, noise).
#include <array>
#include <memory>

#include "modloco/module.hpp"
#include "modloco/types.hpp"

namespace modloco {

class World;

/// the sensors of one module at one control step, read on demand (a controller pays only for what it reads)
class Observation {
 public:
  Observation(const World& w, int module) : world_(&w), module_(module) {}
  int module() const { return module_; }
  /// simulated time at the start of the step (s)
  double time() const;
  /// the control period: one physics step (s)
  double dt() const;
  Mode mode() const;
  /// time spent in the current mode (s)
  double mode_time() const;
  /// joint angle (rad) of axis 0 (yaw, about the long part's z) or 1 (pitch, about the short part's y)
  double joint_angle(int axis) const;
  /// joint angle rate (rad/s)
  double joint_velocity(int axis) const;
  /// torque the joint motor applied about the axis in the last step (N m); 0 while passive
  double motor_torque(int axis) const;
  /// the part touched the ground or the wall in the last step's collision pass
  bool touches_ground(Part p) const;
  /// the part (a box) touched another module's box in the last step's collision pass (docked pairs not tested)
  bool touches_module(Part p) const;
  /// unit vector along gravity in the long part's frame (an IMU's accelerometer at rest, sign flipped): (0, 0, -1)
  /// for a module standing upright
  Vec3 gravity() const;
  /// the module docked on face f, or -1
  int neighbour(Face f) const;
  /// wheel speed (rad/s), 0 left, 1 right: the hinge rate (reference model) or, fast model without wheel bodies,
  /// the speed the driven contacts run at; 0 without wheels
  double wheel_speed(int wheel) const;

 private:
  const World* world_;
  int module_;
};

/// what a controller writes for one module: it starts each step with the commands in force (the last step's)
struct Controls {
  std::array<double, 2> target{0, 0};  ///< joint targets (rad), clamped to the joint limit
  std::array<double, 2> wheel{0, 0};   ///< wheel motor speeds, left and right (rad/s)
  bool passive = true;                 ///< joint motors produce no torque
};

/// a controller of modules in mode 2 (external control); implement act() to write one (docs/library.md)
class Controller {
 public:
  virtual ~Controller() = default;
  /// called every physics step for each module it drives, in module order
  virtual void act(const Observation& obs, Controls& out) = 0;
};

}  // namespace modloco
