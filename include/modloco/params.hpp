#pragma once
/// Parameters of a modloco scenario: every physical and algorithmic constant, with the seed's defaults.
/// SI units unless the member name carries another (`_cm`, `_deg`). The TOML keys are `<section>.<member>`;
/// docs/parameters.md lists them with their ranges (`modloco config --markdown` regenerates it).
#include <cstdint>
#include <string>

namespace modloco {

/// one module (seed §2.2): two boxes joined by a 2-DOF universal joint, two stick-wheels on the long part
struct ModuleParams {
  double long_length = 0.04;        ///< long part length along the module axis (m); seed: 4 cm
  double short_length = 0.02;       ///< short part length (m); seed: 2 cm
  double width = 0.02;              ///< both parts' width (m); seed: 2 cm
  double height = 0.02;             ///< both parts' height (m); seed: 2 cm
  double density = 1000;            ///< body density (kg/m^3); seed: 1 g/cm^3, so 24 g a module
  double joint_limit = 1.5707963267948966;  ///< joint stops, both axes (rad); seed: +-pi/2
  double joint_stop_bounce = 0.1;   ///< restitution at the joint stops (0..1); seed: "small"
  double kp = 40;                   ///< motor gain: velocity = kp (target - angle) (1/s); seed: 40
  double motor_fmax = 5;            ///< motor torque limit (N m); seed: 5
  double wheel_radius = 0.012;      ///< stick-wheel radius (m); seed silent (docs/model.md)
  double wheel_width = 0.004;       ///< stick-wheel thickness along its axle (m); seed silent
  double wheel_mass = 0.001;        ///< each wheel's mass (kg), on top of the 24 g; seed silent
  double wheel_axle_x = -0.005;     ///< axle position along the long part from its centre, + towards the short part (m)
  double wheel_gap = 0.001;         ///< clearance between a wheel and the long part's side (m)
  double wheel_fmax = 0.05;         ///< wheel motor torque limit (N m); seed silent
};

/// the world: ground, arena wall, integrator, contacts, explosion thresholds
struct WorldParams {
  double gravity = 9.81;            ///< gravity along -z (m/s^2)
  double step = 0.001;              ///< physics time step (s); seed: 1 ms
  int iterations = 20;              ///< ODE quickstep iterations per step
  double erp = 0.2;                 ///< global error reduction parameter (ODE default)
  double cfm = 1e-5;                ///< global constraint force mixing (ODE default for doubles)
  double arena_radius = 0.5;        ///< circular arena's inner radius (m); seed silent
  double wall_height = 0.05;        ///< wall height (m)
  int wall_segments = 72;           ///< boxes that make up the circular wall
  double mu_wheel = 1.0;            ///< Coulomb friction of a wheel on the ground or a module
  double mu_body = 0.3;             ///< Coulomb friction between boxes, and boxes on the ground or wall
  double contact_erp = 0.2;         ///< contact softness: ERP of contact joints
  double contact_cfm = 1e-5;        ///< contact softness: CFM of contact joints
  int max_contacts = 4;             ///< contact points kept per colliding pair of geoms
  double explode_speed = 20;        ///< any body faster than this flags the run exploded (m/s)
  double explode_spin = 2000;       ///< any body spinning faster than this flags the run exploded (rad/s)
};

/// Brownian wandering of free modules (seed §2.2.3)
struct WanderParams {
  double avg_speed = 0.05;          ///< starting speed of both wheels, as rim speed (m/s); seed silent
  double period = 0.5;              ///< time between two speed changes (s); seed silent
  double increment = 0.01;          ///< rim speed added to one wheel and taken from the other each period (m/s)
  double max_difference = 0.05;     ///< bound on |left - right| rim speed (m/s), keeps the walk from spinning
  int reverse_every = 3;            ///< every this many periods both speeds may be reversed; seed: 3
  double reverse_probability = 0.5; ///< probability of that reversal; seed: 1/2
};

/// docking (seed §2.2.2)
struct DockParams {
  bool enabled = true;              ///< test collisions for docking at all
  double d_max_cm = 0.24;           ///< largest projection of the centre offset on the normal (cm); seed: 0.24
  double l_max_cm = 0.4;            ///< largest lateral misalignment of the face centres (cm); seed: 0.4
  double delta_max_deg = 7;         ///< largest deviation of the normals from anti-parallel (deg); seed: 7
  double stop = 0.01;               ///< dock joint stops, both axes (rad); seed: +-0.01
  double fmax = 50;                 ///< dock joint holding torque (N m); seed: 50
  double switch_time = 0.5;         ///< time a docked module spends in mode 1 braking before mode 2 (s)
};

/// the assembly experiment (seed §2.2.2): modules dropped in the arena, wandering for a while
struct AssemblyParams {
  int modules = 25;                 ///< number of modules; seed: 25
  double time = 300;                ///< simulated duration (s); seed: 300
  std::uint64_t seed = 1;           ///< experiment seed; every random stream is derived from it
  double sample_interval = 1.0;     ///< metrics time-series interval (s)
  double min_spacing = 0.09;        ///< smallest distance between two module centres at placement (m)
  bool legs = true;                 ///< build the stick-wheels (false: no wheel bodies at all)
};

/// every parameter of one scenario
struct Scenario {
  ModuleParams module;
  WorldParams world;
  WanderParams wander;
  DockParams dock;
  AssemblyParams assembly;
};

}  // namespace modloco
