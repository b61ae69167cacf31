// The World: one compiled model, one engine, the modules' state, the controllers and the docking hook, stepped in
// the order controls -> collision -> docking -> integration -> explosion check. No physics engine is named here.
#include "modloco/world.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <unordered_map>
#include <vector>

#include "docking/docking_hook.hpp"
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
    for (int m : docking.on_contacts(*engine, model, time)) modes.docked(m);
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

namespace {
const char* part_name(Part p) {
  static const char* names[] = {"long part", "short part", "left wheel", "right wheel"};
  return names[static_cast<int>(p)];
}
std::string body_text(int m, Part p) { return "module " + std::to_string(m) + " (" + part_name(p) + ")"; }
std::string millimetres(double metres) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3g mm", metres * 1000);
  return buf;
}

// A first pass in expected linear time: each box holds a ball of its smallest half-extent, and two boxes whose
// balls overlap by more than `limit` overlap at least that deep. Boxes go into a grid of cells as wide as the
// largest ball's diameter, so only neighbouring cells need comparing; the first pair found (in module order)
// ends the pass. Without it a world of thousands of modules stacked in one place spends the collision pass on
// every pair before it is refused (10 000 modules: a minute; issue 22 item 8).
std::string deep_ball_overlap(const World& w, double limit) {
  const ModuleParams& mp = w.scenario().module;
  const double r_long = 0.5 * std::min({mp.long_length, mp.width, mp.height});
  const double r_short = 0.5 * std::min({mp.short_length, mp.width, mp.height});
  const double cell = 2 * std::max(r_long, r_short);
  if (!(cell > 0)) return {};
  struct Ball {
    Vec3 c;
    double r;
    int m;
    Part p;
  };
  std::unordered_map<std::uint64_t, std::vector<Ball>> grid;
  const auto key = [](long long x, long long y, long long z) {
    return (static_cast<std::uint64_t>(x & 0x1fffff) << 42) | (static_cast<std::uint64_t>(y & 0x1fffff) << 21) |
           static_cast<std::uint64_t>(z & 0x1fffff);
  };
  for (int m = 0; m < w.module_count(); ++m)
    for (const Part p : {Part::long_part, Part::short_part}) {
      const Ball b{w.body(m, p).pose.pos, p == Part::long_part ? r_long : r_short, m, p};
      long long ix[3];
      for (int k = 0; k < 3; ++k) {
        if (!std::isfinite(b.c[k])) return {};  // the loader refuses such a world; nothing to say here
        ix[k] = static_cast<long long>(std::floor(b.c[k] / cell));
      }
      for (long long dx = -1; dx <= 1; ++dx)
        for (long long dy = -1; dy <= 1; ++dy)
          for (long long dz = -1; dz <= 1; ++dz) {
            const auto it = grid.find(key(ix[0] + dx, ix[1] + dy, ix[2] + dz));
            if (it == grid.end()) continue;
            for (const Ball& o : it->second) {
              if (o.m == m) continue;
              const double depth = b.r + o.r - norm(b.c - o.c);
              if (depth > limit)
                return body_text(m, p) + " starts inside " + body_text(o.m, o.p) + ": overlap at least " +
                       millimetres(depth) + ", more than world.max_start_depth (" + millimetres(limit) + ")";
            }
          }
      grid[key(ix[0], ix[1], ix[2])].push_back(b);
    }
  return {};
}
}  // namespace

std::string start_overlap_problem(const World& w) {
  const double limit = w.scenario().world.max_start_depth;
  if (std::string why = deep_ball_overlap(w, limit); !why.empty()) return why;
  const Overlap o = w.deepest_overlap();
  if (!(o.depth > limit)) return {};
  const std::string where = o.other < 0 ? "the ground or the wall" : body_text(o.other, o.other_part);
  return body_text(o.module, o.part) + " starts inside " + where + ": overlap " + millimetres(o.depth) +
         ", more than world.max_start_depth (" + millimetres(limit) + ")";
}

std::string start_target_problem(const WorldState& st, const Scenario& s) {
  const double limit = s.module.joint_limit;
  for (std::size_t m = 0; m < st.modules.size(); ++m)
    for (int axis = 0; axis < 2; ++axis) {
      const double t = st.modules[m].target[static_cast<std::size_t>(axis)];
      if (std::abs(t) <= limit + kSavedTargetSlack) continue;
      char why[200];
      std::snprintf(why, sizeof why,
                    "module %zu's joint target on axis %d is %.6g rad, beyond the joint limit module.joint_limit = "
                    "%.6g rad (by more than the %.3g rad a saved world may hold)",
                    m, axis, t, limit, kSavedTargetSlack);
      return why;
    }
  return {};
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

void World::set_gravity(const Vec3& g) { impl_->engine->set_gravity(g); }
void World::scale_module_mass(int m, double factor) {
  if (m < 0 || m >= module_count()) throw std::invalid_argument("scale_module_mass: no module " + std::to_string(m));
  if (!(factor > 0 && factor < 100)) throw std::invalid_argument("scale_module_mass: the factor must be in (0, 100)");
  impl_->engine->scale_mass(m, factor);
}
void World::add_ground_box(const Vec3& centre, const Vec3& size) {
  for (int i = 0; i < 3; ++i)
    if (!std::isfinite(centre[i]) || !(size[i] > 0 && size[i] < 1e3))
      throw std::invalid_argument("add_ground_box: the centre must be finite and each side in (0, 1000) m");
  impl_->engine->add_ground_box(centre, size);
}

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
