// modloco.World, its observations and controls, and controllers written in Python (a pybind11 trampoline).
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "modloco/config.hpp"
#include "modloco/files.hpp"
#include "modloco/world.hpp"
#include "modloco/world_file.hpp"

namespace modloco::python {

using namespace pybind11::literals;

namespace {

// the C++ side of a Python subclass of modloco.Controller: act() calls the Python method (taking the GIL)
class PyController : public Controller {
 public:
  void act(const Observation& obs, Controls& out) override {
    PYBIND11_OVERRIDE_PURE(void, Controller, act, obs, &out);
  }
};

using Array = py::array_t<double>;

Array zeros(std::vector<py::ssize_t> shape) {
  Array a(shape);
  std::fill(a.mutable_data(), a.mutable_data() + a.size(), 0.0);
  return a;
}

// one array per body quantity, shape (modules, 4, k): the parts in Part order; a module without wheels has NaN rows
py::dict bodies(const World& w) {
  const py::ssize_t n = w.module_count();
  Array pos = zeros({n, kParts, 3}), quat = zeros({n, kParts, 4}), lin = zeros({n, kParts, 3}),
        ang = zeros({n, kParts, 3});
  auto P = pos.mutable_unchecked<3>();
  auto Q = quat.mutable_unchecked<3>();
  auto L = lin.mutable_unchecked<3>();
  auto A = ang.mutable_unchecked<3>();
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  for (py::ssize_t m = 0; m < n; ++m)
    for (int p = 0; p < kParts; ++p) {
      BodyState b;
      bool has = true;
      try {
        b = w.body(static_cast<int>(m), static_cast<Part>(p));
      } catch (const std::out_of_range&) {
        has = false;  // no wheel bodies
      }
      for (int k = 0; k < 3; ++k) {
        P(m, p, k) = has ? b.pose.pos[k] : nan;
        L(m, p, k) = has ? b.linvel[k] : nan;
        A(m, p, k) = has ? b.angvel[k] : nan;
      }
      for (int k = 0; k < 4; ++k) Q(m, p, k) = has ? b.pose.q[k] : nan;
    }
  py::dict d("position"_a = pos,
             "quaternion"_a = quat,
             "linear_velocity"_a = lin,
             "angular_velocity"_a = ang);
  return d;
}

// every module's sensors now, one array per sensor, module-major (what each controller would read this step)
py::dict observations(const World& w) {
  const py::ssize_t n = w.module_count();
  Array angle = zeros({n, 2}), rate = zeros({n, 2}), torque = zeros({n, 2}), wheel = zeros({n, 2}),
        gravity = zeros({n, 3}), mode_time = zeros({n});
  py::array_t<bool> ground({n, static_cast<py::ssize_t>(kParts)}), touch({n, static_cast<py::ssize_t>(kParts)});
  py::array_t<int> neighbour({n, static_cast<py::ssize_t>(kFaces)}), mode({n});
  for (py::ssize_t m = 0; m < n; ++m) {
    const Observation o(w, static_cast<int>(m));
    for (int a = 0; a < 2; ++a) {
      angle.mutable_at(m, a) = o.joint_angle(a);
      rate.mutable_at(m, a) = o.joint_velocity(a);
      torque.mutable_at(m, a) = o.motor_torque(a);
      wheel.mutable_at(m, a) = o.wheel_speed(a);
    }
    const Vec3 g = o.gravity();
    for (int k = 0; k < 3; ++k) gravity.mutable_at(m, k) = g[k];
    for (int p = 0; p < kParts; ++p) {
      ground.mutable_at(m, p) = o.touches_ground(static_cast<Part>(p));
      touch.mutable_at(m, p) = o.touches_module(static_cast<Part>(p));
    }
    for (int f = 0; f < kFaces; ++f) neighbour.mutable_at(m, f) = o.neighbour(static_cast<Face>(f));
    mode.mutable_at(m) = static_cast<int>(o.mode());
    mode_time.mutable_at(m) = o.mode_time();
  }
  py::dict d("time"_a = w.time(),
             "joint_angle"_a = angle,
             "joint_velocity"_a = rate,
             "motor_torque"_a = torque,
             "touches_ground"_a = ground,
             "touches_module"_a = touch,
             "gravity"_a = gravity,
             "neighbour"_a = neighbour,
             "wheel_speed"_a = wheel,
             "mode"_a = mode,
             "mode_time"_a = mode_time);
  return d;
}

py::dict metrics_dict(const AssemblyMetrics& a) {
  py::dict d("components"_a = a.components,
             "mean_group_size"_a = a.mean_group_size,
             "mean_connections_per_module"_a = a.mean_connections_per_module,
             "docks"_a = a.docks,
             "largest_group"_a = a.largest_group,
             "singletons"_a = a.singletons,
             "mean_docked_group_size"_a = a.mean_docked_group_size);
  return d;
}

py::dict dock_graph(const World& w) {
  const auto& docks = w.docks();
  const py::ssize_t k = static_cast<py::ssize_t>(docks.size());
  py::array_t<int> edges({k, py::ssize_t{4}});
  Array time = zeros({k});
  for (py::ssize_t i = 0; i < k; ++i) {
    const Dock& d = docks[static_cast<std::size_t>(i)];
    edges.mutable_at(i, 0) = d.a.module;
    edges.mutable_at(i, 1) = static_cast<int>(d.a.face);
    edges.mutable_at(i, 2) = d.b.module;
    edges.mutable_at(i, 3) = static_cast<int>(d.b.face);
    time.mutable_at(i) = d.time;
  }
  py::dict out("edges"_a = edges,
               "time"_a = time,
               "groups"_a = groups(w.module_count(), docks),
               "metrics"_a = metrics_dict(assembly_metrics(w.module_count(), docks)));
  return out;
}

std::unique_ptr<World> load_world(const std::string& path, const py::object& scenario) {
  const Scenario s = scenario_arg(scenario);
  auto w = std::make_unique<World>(s, load_world_file(path));
  // as `modloco assemble --load`: bodies that start inside each other would fly apart on the first step
  if (const std::string why = start_overlap_problem(*w); !why.empty()) throw WorldFileError(path, "modules", why);
  return w;
}

}  // namespace

void bind_world(py::module_& m) {
  py::enum_<Mode>(m, "Mode", "activity mode of a module (the seed's Module::setMode)")
      .value("wander", Mode::wander, "0: wanders by a Brownian walk of its wheel speeds, docks on contact")
      .value("switching", Mode::switching, "1: docked, braking (the dock mode machine)")
      .value("external", Mode::external, "2: external control: a Controller or the setters drive it");
  py::enum_<Part>(m, "Part", "the rigid bodies of a module (index 0..3 of the body arrays)")
      .value("long_part", Part::long_part)
      .value("short_part", Part::short_part)
      .value("wheel_left", Part::wheel_left)
      .value("wheel_right", Part::wheel_right);
  py::enum_<Face>(m, "Face", "the eight docking faces (index 0..7; names as in world files)")
      .value("short_front", Face::short_front)
      .value("short_left", Face::short_left)
      .value("short_right", Face::short_right)
      .value("short_top", Face::short_top)
      .value("short_bottom", Face::short_bottom)
      .value("long_top", Face::long_top)
      .value("long_bottom", Face::long_bottom)
      .value("long_rear", Face::long_rear);

  py::class_<Observation>(m, "Observation", R"(The sensors of one module at one control step, read on demand
(docs/sensors.md). The one act() receives is valid during that call only.)")
      .def_property_readonly("module", &Observation::module, "the module's id")
      .def_property_readonly("time", &Observation::time, "simulated time at the start of the step (s)")
      .def_property_readonly("dt", &Observation::dt, "the control period: one physics step (s)")
      .def_property_readonly("mode", &Observation::mode, "the module's Mode")
      .def_property_readonly("mode_time", &Observation::mode_time, "time spent in the current mode (s)")
      .def("joint_angle", &Observation::joint_angle, py::arg("axis"),
           "joint angle (rad) of axis 0 (yaw, about the long part's z) or 1 (pitch, about the short part's y)")
      .def("joint_velocity", &Observation::joint_velocity, py::arg("axis"), "joint angle rate (rad/s)")
      .def("motor_torque", &Observation::motor_torque, py::arg("axis"),
           "torque the joint motor applied about the axis in the last step (N m); 0 while passive")
      .def("touches_ground", &Observation::touches_ground, py::arg("part"),
           "the Part touched the ground or the wall in the last step's collision pass")
      .def("touches_module", &Observation::touches_module, py::arg("part"),
           "the Part (a box) touched another module's box in the last step (docked pairs not tested)")
      .def("gravity", &Observation::gravity,
           "unit vector along gravity in the long part's frame, (0, 0, -1) standing upright (1)")
      .def("neighbour", &Observation::neighbour, py::arg("face"), "the module docked on Face `face`, or -1")
      .def("wheel_speed", &Observation::wheel_speed, py::arg("wheel"), "wheel speed (rad/s), 0 left, 1 right");

  py::class_<Controls>(m, "Controls", R"(What a controller writes for one module; it arrives holding the commands in
force (the last step's), and what is written stays in force. Assign whole pairs: c.target = (yaw, pitch).)")
      .def(py::init<>(), "commands (0, 0), wheels (0, 0), passive")
      .def_readwrite("target", &Controls::target, "joint targets (yaw, pitch) (rad), clamped to module.joint_limit")
      .def_readwrite("wheel", &Controls::wheel, "wheel motor speeds (left, right) (rad/s)")
      .def_readwrite("passive", &Controls::passive, "True: the joint motors produce no torque");

  py::class_<Controller, PyController, std::shared_ptr<Controller>>(m, "Controller", R"(A controller of modules in
mode 2 (Mode.external). Subclass it and implement act(obs, controls): the World calls it every physics step for
each module it drives, in module order, before the collision pass. Call Controller.__init__ in your __init__.)")
      .def(py::init<>(), "call it from a subclass's __init__")
      .def("act", &Controller::act, py::arg("obs"), py::arg("controls"),
           "write this step's commands for obs.module into `controls` (a Controls)");

  py::class_<BodyState>(m, "BodyState", "pose and velocities of one rigid body")
      .def_property_readonly("position", [](const BodyState& b) { return b.pose.pos; }, "(m)")
      .def_property_readonly("quaternion", [](const BodyState& b) { return b.pose.q; }, "(w, x, y, z)")
      .def_readonly("linear_velocity", &BodyState::linvel, "(m/s)")
      .def_readonly("angular_velocity", &BodyState::angvel, "(rad/s)");

  py::class_<World>(m, "World", R"(A physical world of modules in a circular arena (the seed's World, §5.1).
Lengths in m, angles in rad, time in s; module ids are 0, 1, ... in the order added.)")
      .def(py::init([](const py::object& scenario) { return std::make_unique<World>(scenario_arg(scenario)); }),
           py::arg("scenario") = py::none(),
           "an empty arena running `scenario` (a Scenario, a dict of parameters, or None: the defaults)")
      .def_static("load", &load_world, py::arg("path"), py::arg("scenario") = py::none(),
                  "a world file (world.json of modloco assemble, a group file) continued under `scenario`; raises "
                  "WorldFileError naming the field, or when modules overlap")
      .def(
          "save",
          [](World& w, const std::string& path) {
            w.canonicalise();  // as write_assembly_files: the saved file continues with the very same bits
            write_file_atomic(path, world_to_text(w.state(), config_hash(w.scenario())));
          },
          py::arg("path"),
          "write the world file (docs/world-format.md) atomically; World.load continues it bit for bit")
      .def("add_module", &World::add_module, py::arg("x"), py::arg("y"), py::arg("yaw") = 0.0,
           py::arg("legs") = true, py::arg("mode") = Mode::wander, py::arg("wander_seed") = 0,
           "add a module standing with its long part centred at (x, y) (m), heading `yaw` (rad); legs=False: no "
           "wheel bodies. Returns its id")
      .def("attach", &World::attach, py::arg("a"), py::arg("face_a"), py::arg("b"), py::arg("face_b"),
           py::arg("roll") = 0.0,
           "move module b so that its Face face_b lies flush on face_a of module a (b turned by `roll` (rad) about "
           "the normal) and dock them; ValueError if a face is taken")
      .def("pin", &World::pin, py::arg("module"), "fix a module's long part to the world (cannot be saved)")
      .def(
          "step",
          [](World& w, long n) {
            for (long i = 0; i < n && !w.exploded(); ++i) w.step();
          },
          py::arg("n") = 1,
          "take n physics steps (controllers, collisions and docking, integration); stops once exploded")
      .def("advance_to", &World::advance_to, py::arg("t"), "step until time >= t (s)")
      .def_property_readonly("time", &World::time, "simulated time (s)")
      .def_property_readonly("steps", &World::steps, "physics steps taken")
      .def_property_readonly("dt", [](const World& w) { return w.model().step; },
                             "the step the world takes (s): world.step, or world.fast_step for the fast model")
      .def_property_readonly("module_count", &World::module_count, "modules in the world")
      .def_property_readonly("exploded", &World::exploded, "the simulation blew up (then step() does nothing)")
      .def_property_readonly("explosion", &World::explosion, "why it exploded, '' otherwise")
      .def("mode", &World::mode, py::arg("module"), "the module's Mode")
      .def("set_mode", &World::set_mode, py::arg("module"), py::arg("mode"),
           "as the seed's setMode; entering Mode.external keeps the current joint targets")
      .def("joint_angle", &World::joint_angle, py::arg("module"), py::arg("axis"),
           "joint angle (rad) of axis 0 (yaw) or 1 (pitch)")
      .def("set_joint_target", &World::set_joint_target, py::arg("module"), py::arg("axis"), py::arg("angle"),
           "joint motor target (rad), clamped to the joint limit (mode 2)")
      .def("set_passive", &World::set_passive, py::arg("module"), py::arg("passive"),
           "passive joints produce no torque and move freely")
      .def("set_wheel_speed", &World::set_wheel_speed, py::arg("module"), py::arg("wheel"), py::arg("speed"),
           "wheel speed (rad/s) in mode 2; wheel 0 is left (+y), 1 right")
      // the world keeps the Python controller alive: its act() is the Python object's
      .def("set_controller", &World::set_controller, py::arg("module"), py::arg("controller"), py::keep_alive<1, 3>(),
           "drive the module with a Controller while it is in Mode.external (one may drive many); None: the "
           "setters alone")
      .def("body", &World::body, py::arg("module"), py::arg("part"),
           "one body's state as (position (m), quaternion (w, x, y, z), linear (m/s), angular (rad/s) velocity)")
      .def("bodies", &bodies,
           "every body as numpy arrays (modules, 4 parts, k): 'position' (m), 'quaternion' (w, x, y, z), "
           "'linear_velocity' (m/s), 'angular_velocity' (rad/s); NaN rows for the wheels of a module without")
      .def(
          "joint_angles",
          [](const World& w) {
            Array a = zeros({w.module_count(), 2});
            for (int i = 0; i < w.module_count(); ++i)
              for (int k = 0; k < 2; ++k) a.mutable_at(i, k) = w.joint_angle(i, k);
            return a;
          },
          "joint angles (rad), shape (modules, 2): yaw, pitch")
      .def("observation", [](const World& w, int module) { return Observation(w, module); }, py::arg("module"),
           py::keep_alive<0, 1>(), "the sensors of one module, read now (as a controller would)")
      .def("observations", &observations,
           "every module's sensors as numpy arrays, module-major: joint_angle, joint_velocity, motor_torque (n, 2) "
           "(rad, rad/s, N m), touches_ground, touches_module (n, 4) bool, gravity (n, 3), neighbour (n, 8) "
           "(-1: none), wheel_speed (n, 2) (rad/s), mode (n,), mode_time (n,) (s), time (s)")
      .def("dock_graph", &dock_graph,
           "the docks: 'edges' (k, 4) int [a, face_a, b, face_b], 'time' (k,) when each formed (s), 'groups' "
           "(largest first), 'metrics' (the seed's three and more)")
      .def("metrics", [](const World& w) { return metrics_dict(assembly_metrics(w.module_count(), w.docks())); },
           "the assembly metrics now: components, mean_group_size, mean_connections_per_module, docks, ...")
      .def("module_mass", &World::module_mass, py::arg("module"), "total mass of a module (kg)")
      .def("centre_of_mass", &World::centre_of_mass, py::arg("modules") = std::vector<int>{},
           "centre of mass of the listed modules, all when empty (m)")
      .def("canonicalise", &World::canonicalise,
           "settle the state so that a save now continues bit for bit (save() does it)")
      .def_property_readonly("scenario", [](const World& w) { return Scenario(w.scenario()); },
                             "the Scenario the world runs (a copy)")
      .def_property_readonly("solver_messages", &World::solver_messages, "ODE solver messages since the world was made")
      .def("__repr__", [](const World& w) {
        return "<modloco.World " + std::to_string(w.module_count()) + " modules, t=" + std::to_string(w.time()) +
               " s>";
      });

}

}  // namespace modloco::python
