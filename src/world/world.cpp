// The World: one compiled model, one engine, the modules' state, the controllers and the docking hook, stepped in
// the order controls -> collision -> docking -> integration -> explosion check. No physics engine is named here.
#include "modloco/world.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "assembly/docking_hook.hpp"
#include "control/dock_modes.hpp"
#include "engine/engine.hpp"

namespace modloco {

struct World::Impl {
  const Model model;
  const Scenario& sc = model.scenario;
  std::unique_ptr<Engine> engine = make_engine(model);
  std::vector<ModuleState> mods;  // controller state; body states are the engine's, read on demand
  DockModes modes{sc, mods};       // the mode machine, with the wanderer and the external controllers
  DockingHook docking;
  const World* self = nullptr;
  double time = 0;
  std::uint64_t steps = 0;
  bool exploded = false;
  std::string explosion;

  explicit Impl(const Scenario& s) : model(compile_model(s)) {}

  int add(bool legs) {
    const int id = engine->add_module(legs);
    ModuleState ms;
    ms.id = id;
    ms.legs = legs;
    mods.push_back(ms);
    return id;
  }

  // the controllers' commands of this step, applied to the motors; called once per step before the collision pass
  void control(int m) {
    Controls c;
    modes.act(Observation(*self, m), c);
    engine->actuate(m, {c.wheel, c.passive, c.target});
  }

  void step() {
    if (exploded) return;
    engine->moved();
    for (int m = 0; m < static_cast<int>(mods.size()); ++m) control(m);
    engine->collide();
    for (int m : docking.on_contacts(*engine, sc, time)) modes.docked(m);
    engine->integrate();
    ++steps;
    time = static_cast<double>(steps) * model.step;
    if (const auto bad = engine->unsound_body()) {
      exploded = true;
      explosion = "module " + std::to_string(bad->first) + ": " + bad->second + " at t=" + std::to_string(time) + " s";
    }
    if (model.canonical_steps > 0 && steps % model.canonical_steps == 0 && !exploded) engine->canonicalise();
  }
};

World::World(const Scenario& s) : impl_(std::make_unique<Impl>(s)) { impl_->self = this; }

World::World(const Scenario& s, const WorldState& st) : impl_(std::make_unique<Impl>(s)) {
  Impl& I = *impl_;
  I.self = this;
  for (const ModuleState& ms : st.modules) {
    const int id = I.add(ms.legs);
    I.engine->load_bodies(id, ms.bodies);
    I.mods.back() = ms;
    I.mods.back().id = id;
  }
  for (const Dock& d : st.docks) I.engine->restore_dock(d);
  I.time = st.time;
  I.steps = st.steps;
  I.engine->set_random_state(st.ode_seed);
  I.exploded = st.exploded;
  I.explosion = st.explosion;
}

World::~World() = default;

Overlap World::deepest_overlap() const { return impl_->engine->deepest_overlap(); }

std::string start_overlap_problem(const World& w) {
  const Overlap o = w.deepest_overlap();
  const double limit = w.scenario().world.max_start_depth;
  if (!(o.depth > limit)) return {};
  auto body = [](int m, Part p) {
    static const char* names[] = {"long part", "short part", "left wheel", "right wheel"};
    return "module " + std::to_string(m) + " (" + names[static_cast<int>(p)] + ")";
  };
  char depth[64];
  std::snprintf(depth, sizeof depth, "%.3g mm", o.depth * 1000);
  char lim[64];
  std::snprintf(lim, sizeof lim, "%.3g mm", limit * 1000);
  const std::string where = o.other < 0 ? "the ground or the wall" : body(o.other, o.other_part);
  return body(o.module, o.part) + " starts inside " + where + ": overlap " + depth +
         ", more than world.max_start_depth (" + lim + ")";
}

int World::add_module(double x, double y, double yaw, bool legs, Mode mode, std::uint64_t wander_seed) {
  Impl& I = *impl_;
  I.engine->moved();
  const int id = I.add(legs);
  I.engine->place(id, {{x, y, 0}, qaxis({0, 0, 1}, yaw)});
  I.mods.back().mode = mode;
  I.mods.back().wander = wander_start(I.sc.wander, wander_seed);
  return id;
}

void World::attach(int a, Face fa, int b, Face fb, double roll) {
  Impl& I = *impl_;
  Engine& E = *I.engine;
  E.moved();
  if (a < 0 || b < 0 || a >= module_count() || b >= module_count()) throw std::out_of_range("attach: no such module");
  if (a == b) throw std::invalid_argument("attach: a module cannot dock to itself");
  if (E.face_used(a, fa) || E.face_used(b, fb) || directly_docked(E.docks(), a, b))
    throw std::invalid_argument("attach: face already docked");
  const FaceGeometry ga = face_geometry(I.sc.module, fa), gb = face_geometry(I.sc.module, fb);
  // b's part frame in a's part frame: turn gb.normal onto -ga.normal, roll about it, then bring the centres together
  const Vec3 from = gb.normal, to = -1.0 * ga.normal;
  const Vec3 ax = cross(from, to);
  Quat q;
  if (norm(ax) > 1e-9) q = qaxis((1.0 / norm(ax)) * ax, std::acos(std::clamp(dot(from, to), -1.0, 1.0)));
  else if (dot(from, to) > 0) q = {1, 0, 0, 0};
  else {
    // opposite: half turn about any axis perpendicular to the normal
    const Vec3 perp = std::abs(from[2]) < 0.9 ? Vec3{0, 0, 1} : Vec3{1, 0, 0};
    const Vec3 p = cross(from, perp);
    q = qaxis((1.0 / norm(p)) * p, kPi);
  }
  q = qmul(qaxis(to, roll), q);
  const Pose rel{ga.centre - rotate(q, gb.centre), q};
  const Pose pa_pose = E.body(a, ga.part).pose;
  const Pose target = compose(pa_pose, rel);
  const Pose pb_pose = E.body(b, gb.part).pose;
  E.move(b, compose(target, relative(pb_pose, Pose{})));
  Dock d;
  const bool swap = a > b;
  d.a = {swap ? b : a, swap ? fb : fa};
  d.b = {swap ? a : b, swap ? fa : fb};
  d.time = I.time;
  d.rel = relative(E.body(d.a.module, swap ? gb.part : ga.part).pose, E.body(d.b.module, swap ? ga.part : gb.part).pose);
  Vec3 c1, n1;
  face_world(a, fa, c1, n1);
  E.add_dock(d, c1);
}

void World::pin(int m) { impl_->engine->pin(m); }

void World::step() { impl_->step(); }

void World::advance_to(double t) {
  // compare in whole steps so that repeated calls land on the same step counts
  const auto target = static_cast<std::uint64_t>(std::llround(t / impl_->model.step));
  while (impl_->steps < target && !impl_->exploded) impl_->step();
}

double World::time() const { return impl_->time; }
std::uint64_t World::steps() const { return impl_->steps; }
int World::module_count() const { return static_cast<int>(impl_->mods.size()); }
int World::body_count() const { return impl_->engine->body_count(); }

Mode World::mode(int m) const { return impl_->mods.at(m).mode; }

void World::set_mode(int m, Mode mode) {
  ModuleState& s = impl_->mods.at(m);
  s.mode = mode;
  s.mode_time = 0;
}

double World::joint_angle(int m, int axis) const {
  impl_->mods.at(m);
  return impl_->engine->joint_angle(m, axis);
}

void World::set_joint_target(int m, int axis, double a) {
  const double lim = impl_->sc.module.joint_limit;
  impl_->mods.at(m).target.at(axis) = std::clamp(a, -lim, lim);
}

void World::set_passive(int m, bool passive) { impl_->mods.at(m).passive = passive; }

void World::set_wheel_speed(int m, int wheel, double speed) { impl_->mods.at(m).wheel_speed.at(wheel) = speed; }

void World::set_controller(int m, std::shared_ptr<Controller> c) {
  impl_->mods.at(m);
  impl_->modes.set_external(m, std::move(c));
}

double Observation::time() const { return world_->impl_->time; }
double Observation::dt() const { return world_->impl_->model.step; }
Mode Observation::mode() const { return world_->impl_->mods[static_cast<std::size_t>(module_)].mode; }
double Observation::mode_time() const { return world_->impl_->mods[static_cast<std::size_t>(module_)].mode_time; }
double Observation::joint_angle(int axis) const { return world_->impl_->engine->joint_angle(module_, axis); }
double Observation::joint_velocity(int axis) const { return world_->impl_->engine->joint_rate(module_, axis); }
double Observation::motor_torque(int axis) const { return world_->impl_->engine->motor_torque(module_, axis); }
bool Observation::touches_ground(Part p) const { return world_->impl_->engine->touches_ground(module_, p); }
bool Observation::touches_module(Part p) const { return world_->impl_->engine->touches_module(module_, p); }
double Observation::wheel_speed(int wheel) const { return world_->impl_->engine->wheel_rate(module_, wheel); }

Vec3 Observation::gravity() const {
  const Quat q = world_->impl_->engine->body(module_, Part::long_part).pose.q;
  return rotate(qconj(q), {0, 0, -1});
}

int Observation::neighbour(Face f) const {
  for (const Dock& d : world_->impl_->engine->docks()) {
    if (d.a.module == module_ && d.a.face == f) return d.b.module;
    if (d.b.module == module_ && d.b.face == f) return d.a.module;
  }
  return -1;
}

double World::wheel_command(int m, int wheel) const { return impl_->engine->wheel_command(m, wheel); }

BodyState World::body(int m, Part p) const { return impl_->engine->body(m, p); }

double World::module_mass(int m) const { return impl_->engine->module_mass(m); }

Vec3 World::centre_of_mass(const std::vector<int>& list) const {
  std::vector<int> all;
  if (list.empty())
    for (int m = 0; m < module_count(); ++m) all.push_back(m);
  const auto [sum, total] = impl_->engine->mass_moment(list.empty() ? all : list);
  return total > 0 ? (1.0 / total) * sum : sum;
}

void World::face_world(int m, Face f, Vec3& c, Vec3& n) const {
  modloco::face_world(*impl_->engine, impl_->sc.module, m, f, c, n);
}
const std::vector<Dock>& World::docks() const { return impl_->engine->docks(); }
const ContactStats& World::contact_stats() const { return impl_->engine->contact_stats(); }
const std::vector<std::pair<int, int>>& World::touching() const { return impl_->engine->touching(); }
std::uint64_t World::solver_messages() const { return impl_->engine->solver_messages(); }
std::uint64_t World::solver_fallbacks() const { return impl_->engine->solver_fallbacks(); }

const DockingStats& World::docking_stats() const { return impl_->docking.stats(); }
bool World::exploded() const { return impl_->exploded; }
const std::string& World::explosion() const { return impl_->explosion; }
const Scenario& World::scenario() const { return impl_->sc; }
const Model& World::model() const { return impl_->model; }

void World::canonicalise() { impl_->engine->canonicalise(); }

WorldState World::state() const {
  const Impl& I = *impl_;
  WorldState st;
  st.time = I.time;
  st.steps = I.steps;
  st.ode_seed = I.engine->random_state();
  st.exploded = I.exploded;
  st.explosion = I.explosion;
  st.docks = I.engine->docks();
  for (int m = 0; m < module_count(); ++m) {
    ModuleState ms = I.mods[static_cast<std::size_t>(m)];
    I.engine->saved_bodies(m, ms.bodies);
    ms.joint_angle = {I.engine->joint_angle(m, 0), I.engine->joint_angle(m, 1)};
    st.modules.push_back(ms);
  }
  return st;
}

namespace detail {
const Engine& engine_of(const World& w) { return *w.impl_->engine; }
}  // namespace detail

}  // namespace modloco
