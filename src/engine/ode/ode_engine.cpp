// The ODE backend of the engine seam. The only folder that includes <ode/ode.h>: bodies and geoms of the modules,
// the arena, both models' broad phases, contacts, motors, dock joints, the solvers and the fallback between them.
#include <ode/ode.h>

#include <algorithm>
#include <atomic>
#include <cstdarg>
#include <cmath>
#include <map>
#include <mutex>
#include <set>
#include <stdexcept>
#include <tuple>

#include "engine/engine.hpp"
#include "engine/ode/wall_switch.hpp"
#include "engine/ode/world_access.hpp"

namespace modloco {

namespace {

// set_walls_always_collided (wall_switch.hpp)
std::atomic<bool> g_walls_always_collided{false};

void ode_init_once() {
  static std::once_flag once;
  std::call_once(once, [] { dInitODE2(0); });
}

Vec3 v3(const dReal* p) { return {p[0], p[1], p[2]}; }
Quat q4(const dReal* q) { return {q[0], q[1], q[2], q[3]}; }

// ODE warns "zero length vector in dRFrom2Axes" when the first of a universal joint's axes is set while the
// other still has its zero default; the warning is about that transient state only, so it is muted there
class QuietOde {
 public:
  QuietOde() : previous_(dGetMessageHandler()) { dSetMessageHandler(&ignore); }
  ~QuietOde() { dSetMessageHandler(previous_); }

 private:
  static void ignore(int, const char*, va_list) {}
  dMessageFunction* previous_;
};

// ODE reports solver trouble ("LCP internal error") through a global message handler. While a world steps, its
// messages are counted in that world (ContactStats::solver_messages) instead of printed.
thread_local int* g_solver_messages = nullptr;
void count_message(int, const char*, va_list) {
  if (g_solver_messages) ++*g_solver_messages;
}
class CountOdeMessages {
 public:
  explicit CountOdeMessages(int* counter) : previous_(dGetMessageHandler()) {
    g_solver_messages = counter;
    dSetMessageHandler(&count_message);
  }
  ~CountOdeMessages() {
    dSetMessageHandler(previous_);
    g_solver_messages = nullptr;
  }

 private:
  dMessageFunction* previous_;
};

// collision categories. Wheels touch only the ground: ODE 0.16's cylinder-box test (there is no libccd in
// Debian's build) reports sudden deep contacts that blew up docked groups; see docs/model.md.
constexpr unsigned long kCatGround = 1, kCatWall = 2, kCatBox = 4, kCatWheel = 8;

void set_category(dGeomID g, unsigned long cat) {
  dGeomSetCategoryBits(g, cat);
  switch (cat) {
    case kCatGround: dGeomSetCollideBits(g, kCatBox | kCatWheel); break;
    case kCatWall: dGeomSetCollideBits(g, kCatBox); break;
    case kCatBox: dGeomSetCollideBits(g, kCatGround | kCatWall | kCatBox); break;
    default: dGeomSetCollideBits(g, kCatGround); break;
  }
}

// A motor on a joint's two axes, separate from the joint that carries the stops. ODE's joints combine stop
// and motor in one row and, when a powered joint sits at a stop, add an explicit torque of the full FMax for
// a step (scaled only by the fudge factor): with the seed's 5 N m on 8 g parts that launches the module. A
// separate angular motor is a plain velocity constraint bounded by FMax that the solver balances against the stop.
dJointID make_motor(dWorldID w, dBodyID b1, dBodyID b2, const Vec3& axis1_world, const Vec3& axis2_world) {
  dJointID m = dJointCreateAMotor(w, nullptr);
  dJointAttach(m, b1, b2);
  dJointSetAMotorMode(m, dAMotorUser);
  dJointSetAMotorNumAxes(m, 2);
  dJointSetAMotorAxis(m, 0, 1, axis1_world[0], axis1_world[1], axis1_world[2]);
  dJointSetAMotorAxis(m, 1, 2, axis2_world[0], axis2_world[1], axis2_world[2]);
  return m;
}

// which module and part a geom belongs to; module -1 for the ground and wall
struct GeomTag {
  int module = -1;
  Part part = Part::long_part;
};

struct ModuleBodies {
  bool legs = true;
  std::array<dBodyID, kParts> body{};   // driven wheels: no wheel bodies (their geoms ride on the long part)
  std::array<dGeomID, kParts> geom{};
  std::array<GeomTag, kParts> tag{};
  dJointID joint = nullptr;             // universal joint long <-> short, with the stops
  dJointID motor = nullptr;             // its two motors
  std::array<dJointID, 2> wheel{};      // hinges long <-> wheel (reference model)
  std::array<double, 2> wheel_cmd{0, 0};  // fast model: commanded wheel speeds (rad/s), driving the wheel contacts
  bool anchored = false;                    // module.brake "servo": braked since `anchor` was taken
  Pose anchor;                               // the long part's pose when the brake began
  std::array<double, 2> brake_angle{0, 0};   // the wheel hinges' angles then (rad)
  std::array<bool, kFaces> face_used{};
  dJointFeedback motor_feedback{};      // the joint motor's forces of the last step (motor torque sensor)
  std::array<bool, kParts> on_ground{};  // contacts of the last collision pass, for the sensors
  std::array<bool, kParts> on_module{};
};

}  // namespace

class OdeEngine final : public Engine {
 public:
  explicit OdeEngine(const Model& m) : model(m) {
    ode_init_once();
    world = dWorldCreate();
    space = dHashSpaceCreate(nullptr);
    if (fast) env_space = dSimpleSpaceCreate(nullptr);
    contacts_group = dJointGroupCreate(0);
    dWorldSetGravity(world, 0, 0, -sc.world.gravity);
    dWorldSetERP(world, sc.world.erp);
    dWorldSetCFM(world, sc.world.cfm);
    dWorldSetQuickStepNumIterations(world, model.iterations);
    dWorldSetAutoDisableFlag(world, 0);
    contact_buf.resize(static_cast<std::size_t>(model.max_contacts));
    build_arena();
  }

  ~OdeEngine() override {
    dJointGroupDestroy(contacts_group);
    dSpaceDestroy(space);  // destroys the geoms it holds
    if (bumps) dSpaceDestroy(bumps);
    if (env_space) dSpaceDestroy(env_space);
    dWorldDestroy(world);  // destroys bodies and joints
  }
  OdeEngine(const OdeEngine&) = delete;
  OdeEngine& operator=(const OdeEngine&) = delete;

  // --- the seam ---

  void set_gravity(const Vec3& g) override { dWorldSetGravity(world, g[0], g[1], g[2]); }
  void scale_mass(int m, double factor) override {
    for (dBodyID b : mods.at(m)->body) {
      if (!b) continue;
      dMass mass;
      dBodyGetMass(b, &mass);
      dMassAdjust(&mass, mass.mass * factor);
      dBodySetMass(b, &mass);
    }
  }
  void add_ground_box(const Vec3& centre, const Vec3& size) override {
    // the fast model collides its environment by hand (ground plane and wall only): no boxes there
    if (fast) throw std::invalid_argument("ground boxes need world.model = \"reference\"");
    // a space of their own, collided against the modules' only: hundreds of boxes that never move would
    // otherwise be hashed with the bodies every step
    if (!bumps) bumps = dHashSpaceCreate(nullptr);
    dGeomID g = dCreateBox(bumps, size[0], size[1], size[2]);
    dGeomSetPosition(g, centre[0], centre[1], centre[2]);
    dGeomSetData(g, &env_tag);
    set_category(g, kCatGround);
  }

  int add_module(bool legs) override { return create_module(legs); }

  void place(int m, const Pose& place_pose) override {
    ModuleBodies& mb = *mods.at(m);
    for (int i = 0; i < kParts; ++i)
      if (mb.body[i]) set_pose(mb.body[i], compose(place_pose, canonical(static_cast<Part>(i), mb.legs)));
  }

  void move(int m, const Pose& shift) override {
    for (dBodyID body : mods.at(m)->body)
      if (body) set_pose(body, compose(shift, body_state(body).pose));
  }

  int module_count() const override { return static_cast<int>(mods.size()); }
  bool legs(int m) const override { return mods.at(m)->legs; }

  BodyState body(int m, Part p) const override {
    const ModuleBodies& mb = *mods.at(m);
    dBodyID b = mb.body.at(static_cast<int>(p));
    if (!b && mb.legs && driven) return wheel_state(mb, p);
    if (!b) throw std::out_of_range("module " + std::to_string(m) + " has no wheels");
    return body_state(b);
  }

  void saved_bodies(int m, std::array<BodyState, kParts>& out) const override {
    const ModuleBodies& mb = *mods.at(m);
    for (int i = 0; i < kParts; ++i) {
      if (!mb.body[i] && mb.legs && driven) out[i] = wheel_state(mb, static_cast<Part>(i));
      if (!mb.body[i]) continue;
      out[i] = body_state(mb.body[i]);
      if (auto g = given_q.find(mb.body[i]); g != given_q.end()) out[i].pose.q = g->second;
    }
  }

  void load_bodies(int m, const std::array<BodyState, kParts>& bodies) override {
    ModuleBodies& mb = *mods.at(m);
    const int n = mb.legs && !driven ? kParts : 2;  // driven wheels have no bodies: their states are ignored
    for (int i = 0; i < n; ++i) {
      set_state(mb.body[i], bodies[i]);
      given_q[mb.body[i]] = bodies[i].pose.q;
    }
  }

  void moved() override { given_q.clear(); }

  double joint_angle(int m, int axis) const override { return angle(*mods.at(m), axis); }

  double joint_rate(int m, int axis) const override {
    const ModuleBodies& mb = *mods.at(m);
    return axis == 0 ? dJointGetUniversalAngle1Rate(mb.joint) : dJointGetUniversalAngle2Rate(mb.joint);
  }

  double motor_torque(int m, int axis) const override {
    const ModuleBodies& mb = *mods.at(m);
    dVector3 a;
    dJointGetAMotorAxis(mb.motor, axis, a);
    return dot(v3(mb.motor_feedback.t2), v3(a));
  }

  double wheel_rate(int m, int wheel) const override {
    const ModuleBodies& mb = *mods.at(m);
    if (!mb.legs) return 0.0;
    return driven ? mb.wheel_cmd.at(wheel) : dJointGetHingeAngleRate(mb.wheel.at(wheel));
  }

  bool touches_ground(int m, Part p) const override { return mods.at(m)->on_ground.at(static_cast<int>(p)); }
  bool touches_module(int m, Part p) const override { return mods.at(m)->on_module.at(static_cast<int>(p)); }

  void actuate(int m, const Actuation& a) override {
    ModuleBodies& mb = *mods[static_cast<std::size_t>(m)];
    const ModuleParams& mp = sc.module;
    // module.brake "servo": from the step both wheels are commanded to 0, the module is anchored where it stands (its
    // long part's pose): its wheels run back to the angles they had then, its ground contacts back to where they were
    // (the contacts' surface velocity, in collide())
    const bool brake = servo_brakes && mb.legs && a.wheel[0] == 0 && a.wheel[1] == 0;
    if (!brake) mb.anchored = false;
    else if (!mb.anchored) {
      mb.anchored = true;
      mb.anchor = body_state(mb.body[0]).pose;
      for (int w = 0; w < 2 && !driven; ++w) mb.brake_angle[w] = dJointGetHingeAngle(mb.wheel[w]);
    }
    if (mb.legs && driven) {
      mb.wheel_cmd = a.wheel;
    } else if (mb.legs) {
      for (int w = 0; w < 2; ++w) {
        double vel = a.wheel[w];
        if (brake)
          vel = -mp.brake_erp / model.step *
                std::remainder(dJointGetHingeAngle(mb.wheel[w]) - mb.brake_angle[w], 2 * kPi);
        dJointSetHingeParam(mb.wheel[w], dParamVel, vel);
        dJointSetHingeParam(mb.wheel[w], dParamFMax, mp.wheel_fmax);
      }
    }
    const double fmax = a.passive ? 0.0 : mp.motor_fmax;
    dJointSetAMotorParam(mb.motor, dParamFMax, fmax);
    dJointSetAMotorParam(mb.motor, dParamFMax2, fmax);
    dJointSetAMotorParam(mb.motor, dParamVel, a.passive ? 0.0 : mp.kp * (a.target[0] - angle(mb, 0)));
    dJointSetAMotorParam(mb.motor, dParamVel2, a.passive ? 0.0 : mp.kp * (a.target[1] - angle(mb, 1)));
  }

  double wheel_command(int m, int wheel) const override {
    const ModuleBodies& mb = *mods.at(m);
    if (!mb.legs) return 0.0;
    if (!driven && mb.anchored) return 0.0;  // the command; the hinge's speed is the brake servo's
    return driven ? mb.wheel_cmd.at(wheel) : dJointGetHingeParam(mb.wheel.at(wheel), dParamVel);
  }

  void collide() override {
    stats = {};
    touching_.clear();
    reports.clear();
    for (auto& mb : mods) mb->on_ground = mb->on_module = {};
    if (fast) {
      collide_fast();
    } else {
      // the wall takes part only when some module is within reach of it: far from it (a group moving 20 m from
      // the wall, docs/performance.md) its 72 boxes cost a quarter of a step in the hash space and can make no
      // contact. Disabled geoms are left out of the hash space's pass, and the wall's never move, so they sit
      // behind every module geom in the space's list: the module pairs are found in the same order either way.
      const bool far = walls_out_of_reach();
      if (far) for (dGeomID g : wall) dGeomDisable(g);
      dSpaceCollide(space, this, &OdeEngine::near_callback);
      if (far) for (dGeomID g : wall) dGeomEnable(g);
    }
    if (bumps) dSpaceCollide2(reinterpret_cast<dGeomID>(space), reinterpret_cast<dGeomID>(bumps), this,
                              &OdeEngine::near_callback);
  }
  const std::vector<ContactReport>& contacts() const override { return reports; }
  const ContactStats& contact_stats() const override { return stats; }
  const std::vector<std::pair<int, int>>& touching() const override { return touching_; }

  void integrate() override {
    if (servo_docks) hold_docks();
    // quickstep shuffles constraints with ODE's global generator: give each world its own stream
    dRandSetSeed(ode_seed);
    if (model.solver == Solver::step) {
      const bool retry = model.step_fallback == StepFallback::quickstep;
      if (retry) save_bodies();
      {
        CountOdeMessages count(&stats.solver_messages);
        dWorldStep(world, model.step);
      }
      if (retry && stats.solver_messages > 0) {
        // ODE's exact solver (Dantzig's LCP) gave up on this step and its result is not to be trusted (it once
        // threw a resting docked group at 400 m/s: docs/model.md). The contacts and motors of the step are
        // still in place: redo it from its start with the iterative solver, which always returns an answer.
        restore_bodies();
        CountOdeMessages count(&stats.solver_messages);
        dWorldQuickStep(world, model.step);
        ++fallbacks;
      }
    } else {
      CountOdeMessages count(&stats.solver_messages);
      dWorldQuickStep(world, model.step);
    }
    messages += static_cast<std::uint64_t>(stats.solver_messages);
    ode_seed = dRandGetSeed();
    dJointGroupEmpty(contacts_group);
  }

  // a dock is a universal joint with tight stops and a strong motor holding it: a fixed joint created at
  // once would impose hard constraints that the solver meets with large forces (seed §2.2.2)
  void add_dock(const Dock& d, const Vec3& anchor) override {
    ModuleBodies& A = *mods[d.a.module];
    ModuleBodies& B = *mods[d.b.module];
    const FaceGeometry ga = face_geometry(sc.module, d.a.face);
    const FaceGeometry gb = face_geometry(sc.module, d.b.face);
    dBodyID ba = A.body[static_cast<int>(ga.part)], bb = B.body[static_cast<int>(gb.part)];
    const Quat qa = q4(dBodyGetQuaternion(ba));
    // face tangents: the two local axes other than the normal's
    int axis = 0;
    for (int k = 0; k < 3; ++k)
      if (ga.normal[k] != 0) axis = k;
    Vec3 t1{0, 0, 0}, t2{0, 0, 0};
    t1[(axis + 1) % 3] = 1;
    t2[(axis + 2) % 3] = 1;
    t1 = rotate(qa, t1);
    t2 = rotate(qa, t2);
    dJointID j = dJointCreateUniversal(world, nullptr);
    dJointAttach(j, ba, bb);
    {
      QuietOde quiet;
      dJointSetUniversalAxis1(j, t1[0], t1[1], t1[2]);
      dJointSetUniversalAxis2(j, t2[0], t2[1], t2[2]);
    }
    dJointSetUniversalAnchor(j, anchor[0], anchor[1], anchor[2]);
    for (int p : {dParamLoStop, dParamLoStop2}) dJointSetUniversalParam(j, p, -sc.dock.stop);
    for (int p : {dParamHiStop, dParamHiStop2}) dJointSetUniversalParam(j, p, sc.dock.stop);
    dJointID hold = make_motor(world, ba, bb, t1, t2);
    for (int p : {dParamVel, dParamVel2}) dJointSetAMotorParam(hold, p, 0);
    for (int p : {dParamFMax, dParamFMax2}) dJointSetAMotorParam(hold, p, sc.dock.fmax);
    dock_joints.push_back(j);
    dock_joints.push_back(hold);
    A.face_used[static_cast<int>(d.a.face)] = true;
    B.face_used[static_cast<int>(d.b.face)] = true;
    docks_.push_back(d);
  }

  // rebuild a dock from a file: put b where it was relative to a when the dock formed, make the joint there
  // (its zero angles are that configuration), then put b back
  void restore_dock(const Dock& d) override {
    ModuleBodies& A = *mods[d.a.module];
    ModuleBodies& B = *mods[d.b.module];
    const int pa = static_cast<int>(face_geometry(sc.module, d.a.face).part);
    const int pb = static_cast<int>(face_geometry(sc.module, d.b.face).part);
    const BodyState sa = body_state(A.body[pa]);
    std::array<BodyState, kParts> saved;
    for (int i = 0; i < kParts; ++i)
      if (B.body[i]) saved[i] = body_state(B.body[i]);
    const Pose target = compose(sa.pose, d.rel);
    const Pose shift = compose(target, relative(saved[pb].pose, Pose{}));  // maps b's current frame to target
    for (int i = 0; i < kParts; ++i)
      if (B.body[i]) set_pose(B.body[i], compose(shift, saved[i].pose));
    Vec3 c1, n1, c2, n2;
    face_world(d.a.module, d.a.face, c1, n1);
    face_world(d.b.module, d.b.face, c2, n2);
    add_dock(d, 0.5 * (c1 + c2));
    for (int i = 0; i < kParts; ++i)
      if (B.body[i]) set_pose(B.body[i], saved[i].pose);
  }

  // dock.hold "servo": each dock's motor runs back towards the dock's zero angles, velocity = -hold_erp * angle /
  // step, on both axes. The motor alone (velocity 0) has no positional term: quickstep leaves a small velocity error
  // every step and the angle it integrates is never taken back until the stops (docs/model.md, "Holding still").
  void hold_docks() {
    const double k = sc.dock.hold_erp / model.step;
    for (std::size_t i = 0; i + 1 < dock_joints.size(); i += 2) {
      dJointID j = dock_joints[i], hold = dock_joints[i + 1];
      dJointSetAMotorParam(hold, dParamVel, -k * dJointGetUniversalAngle1(j));
      dJointSetAMotorParam(hold, dParamVel2, -k * dJointGetUniversalAngle2(j));
    }
  }

  const std::vector<Dock>& docks() const override { return docks_; }
  bool face_used(int m, Face f) const override { return mods.at(m)->face_used[static_cast<int>(f)]; }

  // a fixed joint to the static world is a test bench, not a dock: nothing is created between two moving bodies
  void pin(int m) override {
    dJointID j = dJointCreateFixed(world, nullptr);
    dJointAttach(j, mods.at(m)->body[0], nullptr);
    dJointSetFixed(j);
  }

  std::optional<std::pair<int, std::string>> unsound_body() const override {
    for (std::size_t m = 0; m < mods.size(); ++m) {
      for (dBodyID b : mods[m]->body) {
        if (!b) continue;
        if (const std::string why = unsound(body_state(b), sc.world); !why.empty())
          return std::pair{static_cast<int>(m), why};
      }
    }
    return std::nullopt;
  }

  void canonicalise() override;

  Overlap deepest_overlap() const override;

  int body_count() const override {
    // walk every geom of the space and every joint from each body found, and count distinct bodies
    std::set<dBodyID> seen;
    std::vector<dBodyID> todo;
    const int n = dSpaceGetNumGeoms(space);
    for (int i = 0; i < n; ++i)
      if (dBodyID b = dGeomGetBody(dSpaceGetGeom(space, i)); b && seen.insert(b).second) todo.push_back(b);
    while (!todo.empty()) {
      dBodyID b = todo.back();
      todo.pop_back();
      for (int j = 0; j < dBodyGetNumJoints(b); ++j) {
        dJointID jt = dBodyGetJoint(b, j);
        for (int k = 0; k < 2; ++k)
          if (dBodyID o = dJointGetBody(jt, k); o && seen.insert(o).second) todo.push_back(o);
      }
    }
    return static_cast<int>(seen.size());
  }

  double module_mass(int m) const override {
    double total = 0;
    for (dBodyID b : mods.at(m)->body) {
      if (!b) continue;
      dMass mass;
      dBodyGetMass(b, &mass);
      total += mass.mass;
    }
    return total;
  }

  std::pair<Vec3, double> mass_moment(const std::vector<int>& list) const override {
    Vec3 sum{0, 0, 0};
    double total = 0;
    for (int m : list)
      for (dBodyID b : mods.at(m)->body) {
        if (!b) continue;
        dMass mass;
        dBodyGetMass(b, &mass);
        sum = sum + mass.mass * v3(dBodyGetPosition(b));
        total += mass.mass;
      }
    return {sum, total};
  }

  std::uint64_t random_state() const override { return ode_seed; }
  void set_random_state(std::uint64_t s) override { ode_seed = static_cast<unsigned long>(s); }
  std::uint64_t solver_messages() const override { return messages; }
  std::uint64_t solver_fallbacks() const override { return fallbacks; }

  // --- the bare handles, for the benchmark's bare ODE loop (world_access.hpp) ---
  dWorldID ode_world() const { return world; }
  dSpaceID ode_space() const { return space; }
  dSpaceID ode_env_space() const { return env_space; }
  double wheel_surface_speed(dGeomID g) const {
    const auto* t = static_cast<const GeomTag*>(dGeomGetData(g));
    if (!driven || t->module < 0 || t->part < Part::wheel_left) return 0;
    const ModuleBodies& mb = *mods[t->module];
    return mb.wheel_cmd[t->part == Part::wheel_left ? 0 : 1] * sc.module.wheel_radius;
  }

 private:
  const Model& model;
  const Scenario& sc = model.scenario;
  const bool fast = model.fast;
  const bool driven = model.driven;  // fast model without wheel bodies: driven wheel contacts
  const bool servo_docks = model.dock_hold == DockHold::servo;  // dock.hold
  const bool servo_brakes = model.brake == Brake::servo;        // module.brake
  dWorldID world = nullptr;
  dSpaceID space = nullptr;  // the modules' geoms (reference: and the arena's; the fast model never collides it)
  dSpaceID env_space = nullptr;  // fast model: ground and wall, collided by hand
  dSpaceID bumps = nullptr;      // boxes fixed to the world that count as ground (add_ground_box)
  dGeomID ground = nullptr;
  std::vector<dGeomID> wall;     // wall segments, in order of angle
  std::vector<std::array<dReal, 6>> aabb;       // fast model: the box geoms' bounding boxes of this step
  std::vector<std::array<dReal, 6>> wall_aabb;  // fast model: the wall segments' (they never move)
  dJointGroupID contacts_group = nullptr;
  GeomTag env_tag;
  std::vector<std::unique_ptr<ModuleBodies>> mods;
  std::vector<Dock> docks_;
  std::vector<dJointID> dock_joints;
  std::vector<ContactReport> reports;
  std::vector<std::pair<int, int>> touching_;  // module pairs whose boxes touched in the last step
  std::vector<dContact> contact_buf;
  ContactStats stats;
  std::uint64_t messages = 0;
  std::uint64_t fallbacks = 0;  // steps redone with quickstep (world.step_fallback)
  unsigned long ode_seed = 0;
  // quaternions exactly as handed to dBodySetQuaternion (which normalises them) by canonicalise() or by loading,
  // reported by saved_bodies() until the next change so that a saved state loads back to the same bits
  std::map<dBodyID, Quat> given_q;
  // every body's state at the start of a step, for redoing the step (world.step_fallback). That is all a step
  // reads from a body: modloco adds no forces to ODE's accumulators (motors and contacts are joints).
  std::vector<std::pair<dBodyID, BodyState>> saved;

  void build_arena() {
    dSpaceID arena = fast ? env_space : space;
    ground = dCreatePlane(arena, 0, 0, 1, 0);
    dGeomSetData(ground, &env_tag);
    set_category(ground, kCatGround);
    const int n = sc.world.wall_segments;
    const double r = sc.world.arena_radius, t = 0.02, h = sc.world.wall_height;
    const double len = 2 * (r + t) * std::tan(kPi / n) * 1.02;
    for (int i = 0; i < n; ++i) {
      const double a = 2 * kPi * i / n;
      dGeomID g = dCreateBox(arena, t, len, h);
      dGeomSetPosition(g, (r + t / 2) * std::cos(a), (r + t / 2) * std::sin(a), h / 2);
      dMatrix3 R;
      dRFromAxisAndAngle(R, 0, 0, 1, a);
      dGeomSetRotation(g, R);
      dGeomSetData(g, &env_tag);
      set_category(g, kCatWall);
      wall.push_back(g);
    }
  }

  // true when no module geom's bounding box reaches within kWallReach of the wall's inner faces. Every wall box lies
  // beyond the plane of its inner face, at world.arena_radius from the centre, so a geom whose every point is closer
  // to the centre (horizontally) than that touches none of them. A box that is not finite counts as near.
  bool walls_out_of_reach() const {
    if (wall.empty() || g_walls_always_collided.load(std::memory_order_relaxed)) return false;
    const double inside = sc.world.arena_radius - kWallReach;
    for (const auto& mb : mods)
      for (dGeomID g : mb->geom) {
        if (!g) continue;
        dReal b[6];
        dGeomGetAABB(g, b);
        const double x = std::max(std::abs(b[0]), std::abs(b[1])), y = std::max(std::abs(b[2]), std::abs(b[3]));
        if (!(std::hypot(x, y) < inside)) return false;
      }
    return true;
  }

  double rest_height(bool legs) const { return legs ? sc.module.wheel_radius : sc.module.height / 2; }

  // bodies in the module frame: long part centred at the origin raised to its resting height
  Pose canonical(Part p, bool legs) const {
    const ModuleParams& m = sc.module;
    const double z = rest_height(legs);
    switch (p) {
      case Part::long_part: return {{0, 0, z}, {1, 0, 0, 0}};
      case Part::short_part: return {{(m.long_length + m.short_length) / 2, 0, z}, {1, 0, 0, 0}};
      default: {
        const double y = m.width / 2 + m.wheel_gap + m.wheel_width / 2;
        // cylinder axis (local z) along the module's y
        return {{m.wheel_axle_x, p == Part::wheel_left ? y : -y, z}, qaxis({1, 0, 0}, -kPi / 2)};
      }
    }
  }

  static void set_pose(dBodyID b, const Pose& p) {
    dBodySetPosition(b, p.pos[0], p.pos[1], p.pos[2]);
    const dQuaternion q = {p.q[0], p.q[1], p.q[2], p.q[3]};
    dBodySetQuaternion(b, q);
  }
  static void set_state(dBodyID b, const BodyState& st) {
    set_pose(b, st.pose);
    dBodySetLinearVel(b, st.linvel[0], st.linvel[1], st.linvel[2]);
    dBodySetAngularVel(b, st.angvel[0], st.angvel[1], st.angvel[2]);
  }

  // create bodies at the canonical pose (so joint angles are zero there)
  int create_module(bool legs) {
    auto mb = std::make_unique<ModuleBodies>();
    const int id = static_cast<int>(mods.size());
    const ModuleParams& m = sc.module;
    mb->legs = legs;
    const int nparts = legs && !driven ? 4 : 2;
    for (int i = 0; i < nparts; ++i) {
      const Part p = static_cast<Part>(i);
      dBodyID b = dBodyCreate(world);
      dMass mass;
      dGeomID g;
      if (i < 2) {
        const Vec3 h = half_extents(m, p);
        dMassSetBox(&mass, m.density, 2 * h[0], 2 * h[1], 2 * h[2]);
        g = dCreateBox(space, 2 * h[0], 2 * h[1], 2 * h[2]);
      } else {
        dMassSetCylinderTotal(&mass, m.wheel_mass, 3, m.wheel_radius, m.wheel_width);
        g = dCreateCylinder(space, m.wheel_radius, m.wheel_width);
      }
      if (i == 0 && legs && driven) add_wheel_mass(mass);
      dBodySetMass(b, &mass);
      dGeomSetBody(g, b);
      set_category(g, i < 2 ? kCatBox : kCatWheel);
      mb->tag[i] = {id, p};
      dGeomSetData(g, &mb->tag[i]);
      set_pose(b, canonical(p, legs));
      mb->body[i] = b;
      mb->geom[i] = g;
    }
    if (legs && driven) {
      // the wheels as spheres (or, world.fast_wheels "cylinders", the wheels' cylinders) fixed to the long
      // part, touching the ground where the wheels would; their contacts carry the wheel speed (collide())
      const Pose lp = canonical(Part::long_part, legs);
      const bool cylinders = model.fast_wheels == FastWheels::cylinders;
      for (int w = 2; w < 4; ++w) {
        const Part p = static_cast<Part>(w);
        dGeomID g = cylinders ? dCreateCylinder(space, m.wheel_radius, m.wheel_width)
                              : dCreateSphere(space, m.wheel_radius);
        dGeomSetBody(g, mb->body[0]);
        const Pose c = canonical(p, legs);
        const Vec3 off = c.pos - lp.pos;
        dGeomSetOffsetPosition(g, off[0], off[1], off[2]);
        if (cylinders) {
          const dQuaternion q = {c.q[0], c.q[1], c.q[2], c.q[3]};  // the long part's canonical pose is unturned
          dGeomSetOffsetQuaternion(g, q);
        }
        set_category(g, kCatWheel);
        mb->tag[w] = {id, p};
        dGeomSetData(g, &mb->tag[w]);
        mb->geom[w] = g;
      }
    }
    const double z = rest_height(legs);
    mb->joint = dJointCreateUniversal(world, nullptr);
    dJointAttach(mb->joint, mb->body[0], mb->body[1]);
    {
      QuietOde quiet;
      dJointSetUniversalAxis1(mb->joint, 0, 0, 1);
      dJointSetUniversalAxis2(mb->joint, 0, 1, 0);
    }
    dJointSetUniversalAnchor(mb->joint, m.long_length / 2, 0, z);
    for (int param : {dParamLoStop, dParamLoStop2}) dJointSetUniversalParam(mb->joint, param, -m.joint_limit);
    for (int param : {dParamHiStop, dParamHiStop2}) dJointSetUniversalParam(mb->joint, param, m.joint_limit);
    for (int param : {dParamBounce, dParamBounce2}) dJointSetUniversalParam(mb->joint, param, m.joint_stop_bounce);
    mb->motor = make_motor(world, mb->body[0], mb->body[1], {0, 0, 1}, {0, 1, 0});
    dJointSetFeedback(mb->motor, &mb->motor_feedback);
    if (legs && !driven) {
      for (int w = 0; w < 2; ++w) {
        dJointID h = dJointCreateHinge(world, nullptr);
        dJointAttach(h, mb->body[0], mb->body[2 + w]);
        const Pose c = canonical(static_cast<Part>(2 + w), legs);
        dJointSetHingeAnchor(h, c.pos[0], c.pos[1], c.pos[2]);
        // ODE measures hinge rates of body 1 against body 2: -y makes a positive speed roll the module forward
        dJointSetHingeAxis(h, 0, -1, 0);
        mb->wheel[w] = h;
      }
    }
    mods.push_back(std::move(mb));
    return id;
  }

  // fast model: the two wheels' mass joins the long part's (at their axle positions, for the inertia), the centre of
  // mass kept at the part's origin as ODE requires: 0.6 mm ahead of where the wheels would put the part's (the
  // whole module's: 0.4 mm)
  void add_wheel_mass(dMass& mass) const {
    const ModuleParams& m = sc.module;
    const Pose lp = canonical(Part::long_part, true);
    for (Part p : {Part::wheel_left, Part::wheel_right}) {
      dMass wm;
      dMassSetCylinderTotal(&wm, m.wheel_mass, 2, m.wheel_radius, m.wheel_width);
      const Vec3 off = canonical(p, true).pos - lp.pos;
      dMassTranslate(&wm, off[0], off[1], off[2]);
      dMassAdd(&mass, &wm);
    }
    mass.c[0] = mass.c[1] = mass.c[2] = 0;
  }

  // fast model: the state a wheel body would have, fixed to the long part (not turning), for readers
  BodyState wheel_state(const ModuleBodies& mb, Part p) const {
    const BodyState l = body_state(mb.body[0]);
    const Pose rel = relative(canonical(Part::long_part, true), canonical(p, true));
    BodyState w;
    w.pose = compose(l.pose, rel);
    w.linvel = l.linvel + cross(l.angvel, rotate(l.pose.q, rel.pos));
    w.angvel = l.angvel;
    return w;
  }

  double angle(const ModuleBodies& mb, int axis) const {
    return axis == 0 ? dJointGetUniversalAngle1(mb.joint) : dJointGetUniversalAngle2(mb.joint);
  }

  static BodyState body_state(dBodyID b) {
    BodyState s;
    s.pose = {v3(dBodyGetPosition(b)), q4(dBodyGetQuaternion(b))};
    s.linvel = v3(dBodyGetLinearVel(b));
    s.angvel = v3(dBodyGetAngularVel(b));
    return s;
  }

  void face_world(int m, Face f, Vec3& c, Vec3& n) const {
    const FaceGeometry g = face_geometry(sc.module, f);
    const BodyState b = body_state(mods[m]->body[static_cast<int>(g.part)]);
    c = compose(b.pose, {g.centre, {1, 0, 0, 0}}).pos;
    n = rotate(b.pose.q, g.normal);
  }

  static void near_callback(void* data, dGeomID o1, dGeomID o2) { static_cast<OdeEngine*>(data)->collide(o1, o2); }

  static bool overlap(const dReal* a, const dReal* b) {
    return a[0] <= b[1] && b[0] <= a[1] && a[2] <= b[3] && b[2] <= a[3] && a[4] <= b[5] && b[4] <= a[5];
  }

  // fast model's broad phase, in a fixed order: every geom whose bounding box reaches below z = 0 with the ground,
  // every box near the wall with the few wall segments beside it, and the boxes of two modules whose bounding
  // boxes overlap. The pairs it hands to collide() are those the hash space finds (ODE's bounding-box test),
  // found more cheaply; a pair whose bounding boxes overlap may still have no contact, as there.
  void collide_fast() {
    const std::size_t nm = mods.size();
    aabb.resize(2 * nm);
    for (std::size_t i = 0; i < nm; ++i)
      for (int k = 0; k < 2; ++k) dGeomGetAABB(mods[i]->geom[k], aabb[2 * i + k].data());
    const int nw = static_cast<int>(wall.size());
    if (wall_aabb.size() != wall.size()) {
      wall_aabb.resize(wall.size());
      for (int j = 0; j < nw; ++j) dGeomGetAABB(wall[j], wall_aabb[j].data());
    }
    const double radius = sc.world.arena_radius, seg = 2 * kPi / nw;
    for (std::size_t i = 0; i < nm; ++i) {
      const ModuleBodies& mb = *mods[i];
      for (int k = 0; k < kParts; ++k) {
        dGeomID g = mb.geom[k];
        if (!g) continue;
        std::array<dReal, 6> wheel_box{};
        const dReal* b = k < 2 ? aabb[2 * i + k].data() : (dGeomGetAABB(g, wheel_box.data()), wheel_box.data());
        if (b[4] <= 0) collide(g, ground);
        if (k >= 2) continue;  // wheels touch only the ground
        const double cx = (b[0] + b[1]) / 2, cy = (b[2] + b[3]) / 2;
        const double half = std::hypot((b[1] - b[0]) / 2, (b[3] - b[2]) / 2);
        if (std::hypot(cx, cy) + half < radius) continue;
        const int reach = 1 + static_cast<int>(std::ceil(half / (radius * seg)));
        if (2 * reach + 1 >= nw) {
          for (int j = 0; j < nw; ++j)
            if (overlap(b, wall_aabb[j].data())) collide(g, wall[j]);
          continue;
        }
        const int centre = static_cast<int>(std::lround(std::atan2(cy, cx) / seg));
        for (int d = -reach; d <= reach; ++d) {
          const int j = ((centre + d) % nw + nw) % nw;
          if (overlap(b, wall_aabb[j].data())) collide(g, wall[j]);
        }
      }
    }
    for (std::size_t i = 0; i < nm; ++i)
      for (std::size_t j = i + 1; j < nm; ++j)
        for (int a = 0; a < 2; ++a)
          for (int c = 0; c < 2; ++c)
            if (overlap(aabb[2 * i + a].data(), aabb[2 * j + c].data())) collide(mods[i]->geom[a], mods[j]->geom[c]);
  }

  // the pairs collide() makes contacts for: not two environment geoms, not two parts of one module, not docked
  static bool may_touch(dGeomID o1, dGeomID o2) {
    const auto* t1 = static_cast<const GeomTag*>(dGeomGetData(o1));
    const auto* t2 = static_cast<const GeomTag*>(dGeomGetData(o2));
    if (t1->module < 0 && t2->module < 0) return false;
    if (t1->module == t2->module) return false;  // parts of one module never collide with each other
    dBodyID b1 = dGeomGetBody(o1), b2 = dGeomGetBody(o2);
    return !(b1 && b2 && dAreConnectedExcluding(b1, b2, dJointTypeContact));  // docked parts
  }

  void collide(dGeomID o1, dGeomID o2) {
    if (!may_touch(o1, o2)) return;
    const auto* t1 = static_cast<const GeomTag*>(dGeomGetData(o1));
    const auto* t2 = static_cast<const GeomTag*>(dGeomGetData(o2));
    dBodyID b1 = dGeomGetBody(o1), b2 = dGeomGetBody(o2);
    const int n = dCollide(o1, o2, static_cast<int>(contact_buf.size()), &contact_buf[0].geom, sizeof(dContact));
    if (n <= 0) return;
    const bool wheel = t1->part >= Part::wheel_left || t2->part >= Part::wheel_left;
    const bool env = t1->module < 0 || t2->module < 0;
    if (env && !wheel) ++stats.ground_box_pairs;
    for (const GeomTag* t : {t1, t2})
      if (t->module >= 0) (env ? mods[t->module]->on_ground : mods[t->module]->on_module)[static_cast<int>(t->part)] = true;
    // fast model: a wheel's ground contact is a surface of the long part that runs backwards at the rim speed,
    // along the module's heading in the contact plane: friction drives the module as the turning wheel would
    const GeomTag* wt = t1->part >= Part::wheel_left ? t1 : t2;
    const bool drive = driven && wheel;
    Vec3 heading{0, 0, 0};
    double rim = 0;
    if (drive) {
      const ModuleBodies& mb = *mods[wt->module];
      heading = rotate(q4(dBodyGetQuaternion(mb.body[0])), {1, 0, 0});
      rim = mb.wheel_cmd[wt->part == Part::wheel_left ? 0 : 1] * sc.module.wheel_radius;
      if (wt != t1) rim = -rim;  // the surface speed is body 1's relative to body 2
    }
    // a braked module's ground contacts under module.brake "servo"; the surface speed is body 1's relative to body 2
    const GeomTag* mt = t1->module >= 0 ? t1 : t2;
    const ModuleBodies* anchored = env && mods[mt->module]->anchored ? mods[mt->module].get() : nullptr;
    const double anchor_sign = mt == t1 ? 1.0 : -1.0;
    Vec3 mean{0, 0, 0}, normal_sum{0, 0, 0};
    for (int i = 0; i < n; ++i) {
      dContact& c = contact_buf[i];
      stats.max_depth = std::max(stats.max_depth, static_cast<double>(c.geom.depth));
      c.surface.mode = dContactApprox1 | dContactSoftERP | dContactSoftCFM;
      c.surface.mu = wheel ? sc.world.mu_wheel : sc.world.mu_body;
      // two modules' boxes: the contact that decides docking, kept as stiff as the reference's (box_erp/cfm)
      // the environment's (world.ground_spring when set); a wheel on a module's box: contact_erp/cfm
      c.surface.soft_erp = env ? model.ground_erp : wheel ? sc.world.contact_erp : model.box_erp;
      c.surface.soft_cfm = env ? model.ground_cfm : wheel ? sc.world.contact_cfm : model.box_cfm;
      if (drive) {
        // in the friction directions ODE picks itself (dPlaneSpace, as for the reference's wheel contacts), so
        // the friction pyramid lies as it does there
        dVector3 d1, d2;
        dPlaneSpace(c.geom.normal, d1, d2);
        c.surface.mode |= dContactMotion1 | dContactMotion2;
        c.surface.motion1 = rim * dot(heading, v3(d1));
        c.surface.motion2 = rim * dot(heading, v3(d2));
      }
      if (anchored) {
        // module.brake "servo": the module's material point at the contact runs back to where it was when the brake
        // began (friction is a velocity constraint: without this its small errors add up to a slide)
        const Vec3 p = v3(c.geom.pos);
        const Vec3 then = compose(anchored->anchor, relative(body_state(anchored->body[0]).pose, {p, {1, 0, 0, 0}})).pos;
        const Vec3 v = (-sc.module.brake_erp / model.step * anchor_sign) * (p - then);
        dVector3 d1, d2;
        dPlaneSpace(c.geom.normal, d1, d2);
        c.surface.mode |= dContactMotion1 | dContactMotion2;
        c.surface.motion1 = dot(v, v3(d1));
        c.surface.motion2 = dot(v, v3(d2));
      }
      dJointID j = dJointCreateContact(world, contacts_group, &c);
      dJointAttach(j, b1, b2);
      mean = mean + v3(c.geom.pos);
      normal_sum = normal_sum + v3(c.geom.normal);
    }
    if (env || wheel) return;
    touching_.emplace_back(std::min(t1->module, t2->module), std::max(t1->module, t2->module));
    ContactReport k{t1->module, static_cast<int>(t1->part), t2->module, static_cast<int>(t2->part), (1.0 / n) * mean};
    // ODE's contact normal points into o1: out of o1's part it is the opposite
    const double len = norm(normal_sum);
    k.normal = len > 0 ? (-1.0 / len) * normal_sum : normal_sum;
    if (k.m1 > k.m2) {
      std::swap(k.m1, k.m2);
      std::swap(k.p1, k.p2);
      k.normal = -1.0 * k.normal;
    }
    reports.push_back(k);
  }

  void save_bodies() {
    saved.clear();
    for (const auto& mb : mods)
      for (dBodyID b : mb->body)
        if (b) saved.emplace_back(b, body_state(b));
  }
  void restore_bodies() {
    for (const auto& [b, st] : saved) set_state(b, st);
  }
};

// the deepest contact of the pairs the simulation collides, from the current poses; no contact is made. ODE's
// own broad phase picks the pairs (bounding boxes, category and collide bits: two modules' wheels may cross),
// the fast model's environment space included, so this sees what the reference model's step would see.
Overlap OdeEngine::deepest_overlap() const {
  struct Probe {
    Overlap best;
    std::vector<dContactGeom> buf;
  } p;
  p.buf.resize(static_cast<std::size_t>(std::max(8, model.max_contacts)));
  auto cb = [](void* data, dGeomID a, dGeomID b) {
    auto& q = *static_cast<Probe*>(data);
    if (!may_touch(a, b)) return;
    const int n = dCollide(a, b, static_cast<int>(q.buf.size()), q.buf.data(), sizeof(dContactGeom));
    const auto* ta = static_cast<const GeomTag*>(dGeomGetData(a));
    const auto* tb = static_cast<const GeomTag*>(dGeomGetData(b));
    for (int i = 0; i < n; ++i)
      if (q.buf[i].depth > q.best.depth) q.best = {q.buf[i].depth, ta->module, ta->part, tb->module, tb->part};
  };
  dSpaceCollide(space, &p, cb);
  if (env_space) dSpaceCollide2(reinterpret_cast<dGeomID>(space), reinterpret_cast<dGeomID>(env_space), &p, cb);
  if (bumps) dSpaceCollide2(reinterpret_cast<dGeomID>(space), reinterpret_cast<dGeomID>(bumps), &p, cb);
  // the environment is reported as `other`
  if (p.best.module < 0) std::swap(p.best.module, p.best.other), std::swap(p.best.part, p.best.other_part);
  return p.best;
}

void OdeEngine::canonicalise() {
  // ODE normalises a quaternion on every dBodySetQuaternion, and about one in seven unit quaternions is not a
  // fixed point of that normalisation (it alternates between two neighbours). So: hand each body its current
  // quaternion q once, which leaves the body at N(q), and save q itself. Loading q gives N(q) again, which is
  // exactly what this world now holds.
  //
  // The dock joints are rebuilt as a loader rebuilds them (from each dock's recorded relative pose): ODE keeps a
  // joint's anchors and axes in body frames computed from world coordinates, so a rebuilt joint differs from
  // the original in the last bits. Rebuilding here too gives both worlds the very same joints, in the same order.
  if (!given_q.empty()) return;  // nothing moved since the last time: already settled
  for (auto& mb : mods)
    for (dBodyID b : mb->body) {
      if (!b) continue;
      const Quat q = q4(dBodyGetQuaternion(b));
      const dQuaternion dq = {q[0], q[1], q[2], q[3]};
      dBodySetQuaternion(b, dq);
      given_q[b] = q;
    }
  const std::vector<Dock> old = docks_;
  for (dJointID j : dock_joints) dJointDestroy(j);
  dock_joints.clear();
  docks_.clear();
  for (const Dock& d : old) {
    mods[d.a.module]->face_used[static_cast<int>(d.a.face)] = false;
    mods[d.b.module]->face_used[static_cast<int>(d.b.face)] = false;
  }
  for (const Dock& d : old) restore_dock(d);
}

std::unique_ptr<Engine> make_ode_engine(const Model& model) { return std::make_unique<OdeEngine>(model); }

}  // namespace modloco

namespace modloco::detail {
namespace {
const OdeEngine& ode(World& w) { return dynamic_cast<const OdeEngine&>(engine_of(w)); }
}  // namespace
dWorldID WorldAccess::ode_world(World& w) { return ode(w).ode_world(); }
dSpaceID WorldAccess::ode_space(World& w) { return ode(w).ode_space(); }
dSpaceID WorldAccess::env_space(World& w) { return ode(w).ode_env_space(); }
double WorldAccess::wheel_surface_speed(World& w, dGeomID g) { return ode(w).wheel_surface_speed(g); }
void set_walls_always_collided(bool on) { g_walls_always_collided.store(on); }
}  // namespace modloco::detail
