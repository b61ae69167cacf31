// The world on ODE. The only translation unit (with its siblings in src/physics) that includes <ode/ode.h>.
#include "modloco/world.hpp"

#include <ode/ode.h>

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <cmath>
#include <map>
#include <mutex>
#include <set>
#include <stdexcept>
#include <tuple>

#include "modloco/docking.hpp"
#include "physics/world_access.hpp"

namespace modloco {

namespace {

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
  std::array<dBodyID, kParts> body{};   // driven wheels: no wheel bodies (their geoms ride on the long part)
  std::array<dGeomID, kParts> geom{};
  std::array<GeomTag, kParts> tag{};
  dJointID joint = nullptr;             // universal joint long <-> short, with the stops
  dJointID motor = nullptr;             // its two motors
  std::array<dJointID, 2> wheel{};      // hinges long <-> wheel (reference model)
  std::array<double, 2> wheel_cmd{0, 0};  // fast model: commanded wheel speeds (rad/s), driving the wheel contacts
  std::array<bool, kFaces> face_used{};
  ModuleState st;                       // controller state; body states are read from ODE on demand
};

struct Candidate {
  int m1, p1, m2, p2;
  Vec3 point;  // mean contact position
  bool operator<(const Candidate& o) const { return std::tie(m1, p1, m2, p2) < std::tie(o.m1, o.p1, o.m2, o.p2); }
};

}  // namespace

struct World::Impl {
  const Model model;
  const Scenario& sc = model.scenario;  // as given: the effective step, solver and contacts are model's
  const bool fast = model.fast;
  const bool driven = model.driven;     // fast model without wheel bodies: driven wheel contacts
  dWorldID world = nullptr;
  dSpaceID space = nullptr;  // the modules' geoms (reference: and the arena's; the fast model never collides it)
  dSpaceID env_space = nullptr;  // fast model: ground and wall, collided by hand
  dGeomID ground = nullptr;
  std::vector<dGeomID> wall;     // wall segments, in order of angle
  std::vector<std::array<dReal, 6>> aabb;       // fast model: the box geoms' bounding boxes of this step
  std::vector<std::array<dReal, 6>> wall_aabb;  // fast model: the wall segments' (they never move)
  dJointGroupID contacts = nullptr;
  GeomTag env_tag;
  std::vector<dGeomID> env_geoms;
  std::vector<std::unique_ptr<ModuleBodies>> mods;
  std::vector<Dock> docks;
  std::vector<dJointID> dock_joints;
  std::vector<Candidate> candidates;
  std::vector<std::pair<int, int>> touching;  // module pairs whose boxes touched in the last step
  std::vector<dContact> contact_buf;
  DockingStats stats;
  ContactStats contact_stats;
  std::uint64_t solver_messages = 0;
  std::uint64_t solver_fallbacks = 0;  // steps redone with quickstep (world.step_fallback)
  double time = 0;
  std::uint64_t steps = 0;
  unsigned long ode_seed = 0;
  bool exploded = false;
  std::string explosion;
  // quaternions exactly as handed to dBodySetQuaternion (which normalises them) by canonicalise() or by loading,
  // reported by state() until the next change so that a saved state loads back to the same bits
  std::map<dBodyID, Quat> given_q;

  explicit Impl(const Scenario& s) : model(compile_model(s)) {
    ode_init_once();
    world = dWorldCreate();
    space = dHashSpaceCreate(nullptr);
    if (fast) env_space = dSimpleSpaceCreate(nullptr);
    contacts = dJointGroupCreate(0);
    dWorldSetGravity(world, 0, 0, -sc.world.gravity);
    dWorldSetERP(world, sc.world.erp);
    dWorldSetCFM(world, sc.world.cfm);
    dWorldSetQuickStepNumIterations(world, model.iterations);
    dWorldSetAutoDisableFlag(world, 0);
    contact_buf.resize(static_cast<std::size_t>(model.max_contacts));
    build_arena();
  }

  ~Impl() {
    dJointGroupDestroy(contacts);
    dSpaceDestroy(space);  // destroys the geoms it holds
    if (env_space) dSpaceDestroy(env_space);
    dWorldDestroy(world);  // destroys bodies and joints
  }

  void build_arena() {
    dSpaceID arena = fast ? env_space : space;
    ground = dCreatePlane(arena, 0, 0, 1, 0);
    dGeomSetData(ground, &env_tag);
    set_category(ground, kCatGround);
    env_geoms.push_back(ground);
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
      env_geoms.push_back(g);
      wall.push_back(g);
    }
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

  // create bodies at the canonical pose (so joint angles are zero there), then move them to `place`
  ModuleBodies& create_module(bool legs) {
    auto mb = std::make_unique<ModuleBodies>();
    const int id = static_cast<int>(mods.size());
    const ModuleParams& m = sc.module;
    mb->st.id = id;
    mb->st.legs = legs;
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
    return *mods.back();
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

  void place(ModuleBodies& mb, const Pose& place_pose) {
    for (int i = 0; i < kParts; ++i)
      if (mb.body[i]) set_pose(mb.body[i], compose(place_pose, canonical(static_cast<Part>(i), mb.st.legs)));
  }

  double angle(const ModuleBodies& mb, int axis) const {
    return axis == 0 ? dJointGetUniversalAngle1(mb.joint) : dJointGetUniversalAngle2(mb.joint);
  }

  // motors from the module's mode; called once per step before integration
  void control(ModuleBodies& mb) {
    ModuleState& s = mb.st;
    const ModuleParams& m = sc.module;
    const double dt = model.step;
    s.mode_time += dt;
    if (s.mode == Mode::switching && s.mode_time >= sc.dock.switch_time) {
      // docked and braked: hold the joints where they are, from now on under external control
      s.mode = Mode::external;
      s.mode_time = 0;
      s.passive = false;
      s.target = {angle(mb, 0), angle(mb, 1)};
    }
    std::array<double, 2> wheel{0, 0};
    if (s.mode == Mode::wander) {
      wander_advance(sc.wander, s.wander, dt);
      wheel = {s.wander.left / m.wheel_radius, s.wander.right / m.wheel_radius};
    } else if (s.mode == Mode::external) {
      wheel = s.wheel_speed;
    }
    if (s.legs && driven) {
      mb.wheel_cmd = wheel;
    } else if (s.legs) {
      for (int w = 0; w < 2; ++w) {
        dJointSetHingeParam(mb.wheel[w], dParamVel, wheel[w]);
        dJointSetHingeParam(mb.wheel[w], dParamFMax, m.wheel_fmax);
      }
    }
    const bool passive = s.passive || s.mode != Mode::external;
    const double fmax = passive ? 0.0 : m.motor_fmax;
    dJointSetAMotorParam(mb.motor, dParamFMax, fmax);
    dJointSetAMotorParam(mb.motor, dParamFMax2, fmax);
    dJointSetAMotorParam(mb.motor, dParamVel, passive ? 0.0 : m.kp * (s.target[0] - angle(mb, 0)));
    dJointSetAMotorParam(mb.motor, dParamVel2, passive ? 0.0 : m.kp * (s.target[1] - angle(mb, 1)));
  }

  static void near_callback(void* data, dGeomID o1, dGeomID o2) { static_cast<Impl*>(data)->collide(o1, o2); }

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

  // the deepest contact of the pairs the simulation collides, from the current poses; no contact is made. ODE's
  // own broad phase picks the pairs (bounding boxes, category and collide bits: two modules' wheels may cross),
  // the fast model's environment space included, so this sees what the reference model's step would see.
  Overlap deepest_overlap() {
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
    // the environment is reported as `other`
    if (p.best.module < 0) std::swap(p.best.module, p.best.other), std::swap(p.best.part, p.best.other_part);
    return p.best;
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
    if (env && !wheel) ++contact_stats.ground_box_pairs;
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
    Vec3 mean{0, 0, 0};
    for (int i = 0; i < n; ++i) {
      dContact& c = contact_buf[i];
      contact_stats.max_depth = std::max(contact_stats.max_depth, static_cast<double>(c.geom.depth));
      c.surface.mode = dContactApprox1 | dContactSoftERP | dContactSoftCFM;
      c.surface.mu = wheel ? sc.world.mu_wheel : sc.world.mu_body;
      // two modules' boxes: the contact that decides docking, kept as stiff as the reference's (box_erp/cfm)
      c.surface.soft_erp = env || wheel ? sc.world.contact_erp : model.box_erp;
      c.surface.soft_cfm = env || wheel ? sc.world.contact_cfm : model.box_cfm;
      if (drive) {
        // in the friction directions ODE picks itself (dPlaneSpace, as for the reference's wheel contacts), so
        // the friction pyramid lies as it does there
        dVector3 d1, d2;
        dPlaneSpace(c.geom.normal, d1, d2);
        c.surface.mode |= dContactMotion1 | dContactMotion2;
        c.surface.motion1 = rim * dot(heading, v3(d1));
        c.surface.motion2 = rim * dot(heading, v3(d2));
      }
      dJointID j = dJointCreateContact(world, contacts, &c);
      dJointAttach(j, b1, b2);
      mean = mean + v3(c.geom.pos);
    }
    if (env || wheel) return;
    touching.emplace_back(std::min(t1->module, t2->module), std::max(t1->module, t2->module));
    if (!sc.dock.enabled) return;
    Candidate k{t1->module, static_cast<int>(t1->part), t2->module, static_cast<int>(t2->part), (1.0 / n) * mean};
    if (k.m1 > k.m2) {
      std::swap(k.m1, k.m2);
      std::swap(k.p1, k.p2);
    }
    candidates.push_back(k);
  }

  BodyState body_state(dBodyID b) const {
    BodyState s;
    s.pose = {v3(dBodyGetPosition(b)), q4(dBodyGetQuaternion(b))};
    s.linvel = v3(dBodyGetLinearVel(b));
    s.angvel = v3(dBodyGetAngularVel(b));
    return s;
  }

  bool directly_docked(int a, int b) const {
    for (const Dock& d : docks)
      if ((d.a.module == a && d.b.module == b) || (d.a.module == b && d.b.module == a)) return true;
    return false;
  }

  void face_world(int m, Face f, Vec3& c, Vec3& n) const {
    const FaceGeometry g = face_geometry(sc.module, f);
    const BodyState b = body_state(mods[m]->body[static_cast<int>(g.part)]);
    c = compose(b.pose, {g.centre, {1, 0, 0, 0}}).pos;
    n = rotate(b.pose.q, g.normal);
  }

  // docking tests for this step's candidate collisions, in a fixed order so results are reproducible
  void process_candidates() {
    std::sort(candidates.begin(), candidates.end());
    candidates.erase(std::unique(candidates.begin(), candidates.end(),
                                 [](const Candidate& x, const Candidate& y) { return !(x < y) && !(y < x); }),
                     candidates.end());
    for (const Candidate& k : candidates) {
      ++stats.tested;
      const ModuleBodies& A = *mods[k.m1];
      const ModuleBodies& B = *mods[k.m2];
      const BodyState sa = body_state(A.body[k.p1]), sb = body_state(B.body[k.p2]);
      const int fa = face_at(sc.module, static_cast<Part>(k.p1), relative(sa.pose, {k.point, {1, 0, 0, 0}}).pos);
      const int fb = face_at(sc.module, static_cast<Part>(k.p2), relative(sb.pose, {k.point, {1, 0, 0, 0}}).pos);
      if (fa < 0 || fb < 0 || A.face_used[fa] || B.face_used[fb] || directly_docked(k.m1, k.m2)) {
        ++stats.refused_face;
        continue;
      }
      Vec3 c1, n1, c2, n2;
      face_world(k.m1, static_cast<Face>(fa), c1, n1);
      face_world(k.m2, static_cast<Face>(fb), c2, n2);
      const DockMeasure dm = measure_docking(c1, n1, c2, n2, sc.dock);
      if (!dm.d_ok) ++stats.refused_d;
      else if (!dm.l_ok) ++stats.refused_l;
      else if (!dm.delta_ok) ++stats.refused_delta;
      if (!dm.accepted()) continue;
      ++stats.accepted;
      Dock d;
      d.a = {k.m1, static_cast<Face>(fa)};
      d.b = {k.m2, static_cast<Face>(fb)};
      d.time = time;
      d.rel = relative(sa.pose, sb.pose);
      make_dock_joint(d, 0.5 * (c1 + c2));
      docks.push_back(d);
      for (int mi : {k.m1, k.m2}) {
        ModuleState& s = mods[mi]->st;
        if (s.mode == Mode::wander) {
          s.mode = Mode::switching;
          s.mode_time = 0;
        }
      }
    }
    candidates.clear();
  }

  // a dock is a universal joint with tight stops and a strong motor holding it: a fixed joint created at
  // once would impose hard constraints that the solver meets with large forces (seed §2.2.2)
  void make_dock_joint(const Dock& d, const Vec3& anchor) {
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
  }

  // rebuild a dock from a file: put b where it was relative to a when the dock formed, make the joint there
  // (its zero angles are that configuration), then put b back
  void restore_dock(const Dock& d) {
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
    make_dock_joint(d, 0.5 * (c1 + c2));
    docks.push_back(d);
    for (int i = 0; i < kParts; ++i)
      if (B.body[i]) set_pose(B.body[i], saved[i].pose);
  }

  void check_explosion() {
    for (const auto& mb : mods) {
      for (dBodyID b : mb->body) {
        if (!b) continue;
        const BodyState s = body_state(b);
        bool finite = true;
        for (double x : {s.pose.pos[0], s.pose.pos[1], s.pose.pos[2], s.linvel[0], s.linvel[1], s.linvel[2],
                         s.angvel[0], s.angvel[1], s.angvel[2]})
          finite = finite && std::isfinite(x);
        std::string why;
        if (!finite) why = "non-finite position or velocity";
        else if (norm(s.linvel) > sc.world.explode_speed) why = "speed above world.explode_speed";
        else if (norm(s.angvel) > sc.world.explode_spin) why = "spin above world.explode_spin";
        if (!why.empty()) {
          exploded = true;
          explosion = "module " + std::to_string(mb->st.id) + ": " + why + " at t=" + std::to_string(time) + " s";
          return;
        }
      }
    }
  }

  // every body's state at the start of a step, for redoing the step (world.step_fallback). That is all a step
  // reads from a body: modloco adds no forces to ODE's accumulators (motors and contacts are joints).
  std::vector<std::pair<dBodyID, BodyState>> saved_bodies;
  void save_bodies() {
    saved_bodies.clear();
    for (const auto& mb : mods)
      for (dBodyID b : mb->body)
        if (b) saved_bodies.emplace_back(b, body_state(b));
  }
  void restore_bodies() {
    for (const auto& [b, st] : saved_bodies) set_state(b, st);
  }

  void step() {
    if (exploded) return;
    given_q.clear();
    contact_stats = {};
    touching.clear();
    for (auto& mb : mods) control(*mb);
    if (fast) collide_fast();
    else dSpaceCollide(space, this, &Impl::near_callback);
    process_candidates();
    // quickstep shuffles constraints with ODE's global generator: give each world its own stream
    dRandSetSeed(ode_seed);
    if (model.solver == Solver::step) {
      const bool retry = model.step_fallback == StepFallback::quickstep;
      if (retry) save_bodies();
      {
        CountOdeMessages count(&contact_stats.solver_messages);
        dWorldStep(world, model.step);
      }
      if (retry && contact_stats.solver_messages > 0) {
        // ODE's exact solver (Dantzig's LCP) gave up on this step and its result is not to be trusted (it once
        // threw a resting docked group at 400 m/s: docs/model.md). The contacts and motors of the step are
        // still in place: redo it from its start with the iterative solver, which always returns an answer.
        restore_bodies();
        CountOdeMessages count(&contact_stats.solver_messages);
        dWorldQuickStep(world, model.step);
        ++solver_fallbacks;
      }
    } else {
      CountOdeMessages count(&contact_stats.solver_messages);
      dWorldQuickStep(world, model.step);
    }
    solver_messages += static_cast<std::uint64_t>(contact_stats.solver_messages);
    ode_seed = dRandGetSeed();
    dJointGroupEmpty(contacts);
    ++steps;
    time = static_cast<double>(steps) * model.step;
    check_explosion();
    if (model.canonical_steps > 0 && steps % model.canonical_steps == 0 && !exploded) canonicalise();
  }

  void canonicalise();
};

World::World(const Scenario& s) : impl_(std::make_unique<Impl>(s)) {}

World::World(const Scenario& s, const WorldState& st) : impl_(std::make_unique<Impl>(s)) {
  Impl& I = *impl_;
  for (const ModuleState& ms : st.modules) {
    ModuleBodies& mb = I.create_module(ms.legs);
    const int n = ms.legs && !I.driven ? kParts : 2;  // driven wheels have no bodies: their states are ignored
    for (int i = 0; i < n; ++i) {
      Impl::set_state(mb.body[i], ms.bodies[i]);
      I.given_q[mb.body[i]] = ms.bodies[i].pose.q;
    }
    const int id = mb.st.id;
    mb.st = ms;
    mb.st.id = id;
  }
  for (const Dock& d : st.docks) I.restore_dock(d);
  I.time = st.time;
  I.steps = st.steps;
  I.ode_seed = static_cast<unsigned long>(st.ode_seed);
  I.exploded = st.exploded;
  I.explosion = st.explosion;
}

World::~World() = default;

Overlap World::deepest_overlap() const { return impl_->deepest_overlap(); }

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
  impl_->given_q.clear();
  ModuleBodies& mb = impl_->create_module(legs);
  impl_->place(mb, {{x, y, 0}, qaxis({0, 0, 1}, yaw)});
  mb.st.mode = mode;
  mb.st.wander = wander_start(impl_->sc.wander, wander_seed);
  return mb.st.id;
}

void World::attach(int a, Face fa, int b, Face fb, double roll) {
  Impl& I = *impl_;
  I.given_q.clear();
  ModuleBodies& A = *I.mods.at(a);
  ModuleBodies& B = *I.mods.at(b);
  if (a == b) throw std::invalid_argument("attach: a module cannot dock to itself");
  if (A.face_used[static_cast<int>(fa)] || B.face_used[static_cast<int>(fb)] || I.directly_docked(a, b))
    throw std::invalid_argument("attach: face already docked");
  const FaceGeometry ga = face_geometry(I.sc.module, fa), gb = face_geometry(I.sc.module, fb);
  const int pa = static_cast<int>(ga.part), pb = static_cast<int>(gb.part);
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
  const Pose pa_pose = I.body_state(A.body[pa]).pose;
  const Pose target = compose(pa_pose, rel);
  const Pose pb_pose = I.body_state(B.body[pb]).pose;
  const Pose shift = compose(target, relative(pb_pose, Pose{}));
  for (dBodyID body : B.body)
    if (body) Impl::set_pose(body, compose(shift, I.body_state(body).pose));
  Dock d;
  const bool swap = a > b;
  d.a = {swap ? b : a, swap ? fb : fa};
  d.b = {swap ? a : b, swap ? fa : fb};
  d.time = I.time;
  const ModuleBodies& lo = *I.mods[d.a.module];
  const ModuleBodies& hi = *I.mods[d.b.module];
  d.rel = relative(I.body_state(lo.body[swap ? pb : pa]).pose, I.body_state(hi.body[swap ? pa : pb]).pose);
  Vec3 c1, n1;
  I.face_world(a, fa, c1, n1);
  I.make_dock_joint(d, c1);
  I.docks.push_back(d);
}

// a fixed joint to the static world is a test bench, not a dock: nothing is created between two moving bodies
void World::pin(int m) {
  dJointID j = dJointCreateFixed(impl_->world, nullptr);
  dJointAttach(j, impl_->mods.at(m)->body[0], nullptr);
  dJointSetFixed(j);
}

void World::step() { impl_->step(); }

void World::advance_to(double t) {
  // compare in whole steps so that repeated calls land on the same step counts
  const auto target = static_cast<std::uint64_t>(std::llround(t / impl_->model.step));
  while (impl_->steps < target && !impl_->exploded) impl_->step();
}

double World::time() const { return impl_->time; }
std::uint64_t World::steps() const { return impl_->steps; }
int World::module_count() const { return static_cast<int>(impl_->mods.size()); }

int World::body_count() const {
  // walk every geom of the space and every joint from each body found, and count distinct bodies
  std::set<dBodyID> seen;
  std::vector<dBodyID> todo;
  const int n = dSpaceGetNumGeoms(impl_->space);
  for (int i = 0; i < n; ++i)
    if (dBodyID b = dGeomGetBody(dSpaceGetGeom(impl_->space, i)); b && seen.insert(b).second) todo.push_back(b);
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

Mode World::mode(int m) const { return impl_->mods.at(m)->st.mode; }

void World::set_mode(int m, Mode mode) {
  ModuleState& s = impl_->mods.at(m)->st;
  s.mode = mode;
  s.mode_time = 0;
}

double World::joint_angle(int m, int axis) const { return impl_->angle(*impl_->mods.at(m), axis); }

void World::set_joint_target(int m, int axis, double a) {
  const double lim = impl_->sc.module.joint_limit;
  impl_->mods.at(m)->st.target.at(axis) = std::clamp(a, -lim, lim);
}

void World::set_passive(int m, bool passive) { impl_->mods.at(m)->st.passive = passive; }

void World::set_wheel_speed(int m, int wheel, double speed) { impl_->mods.at(m)->st.wheel_speed.at(wheel) = speed; }

double World::wheel_command(int m, int wheel) const {
  const ModuleBodies& mb = *impl_->mods.at(m);
  if (!mb.st.legs) return 0.0;
  return impl_->driven ? mb.wheel_cmd.at(wheel) : dJointGetHingeParam(mb.wheel.at(wheel), dParamVel);
}

BodyState World::body(int m, Part p) const {
  const ModuleBodies& mb = *impl_->mods.at(m);
  dBodyID b = mb.body.at(static_cast<int>(p));
  if (!b && mb.st.legs && impl_->driven) return impl_->wheel_state(mb, p);
  if (!b) throw std::out_of_range("module " + std::to_string(m) + " has no wheels");
  return impl_->body_state(b);
}

double World::module_mass(int m) const {
  double total = 0;
  for (dBodyID b : impl_->mods.at(m)->body) {
    if (!b) continue;
    dMass mass;
    dBodyGetMass(b, &mass);
    total += mass.mass;
  }
  return total;
}

Vec3 World::centre_of_mass(const std::vector<int>& list) const {
  Vec3 sum{0, 0, 0};
  double total = 0;
  auto add = [&](int m) {
    for (dBodyID b : impl_->mods.at(m)->body) {
      if (!b) continue;
      dMass mass;
      dBodyGetMass(b, &mass);
      sum = sum + mass.mass * v3(dBodyGetPosition(b));
      total += mass.mass;
    }
  };
  if (list.empty())
    for (int m = 0; m < module_count(); ++m) add(m);
  else
    for (int m : list) add(m);
  return total > 0 ? (1.0 / total) * sum : sum;
}

void World::face_world(int m, Face f, Vec3& c, Vec3& n) const { impl_->face_world(m, f, c, n); }
const std::vector<Dock>& World::docks() const { return impl_->docks; }
const ContactStats& World::contact_stats() const { return impl_->contact_stats; }
const std::vector<std::pair<int, int>>& World::touching() const { return impl_->touching; }
std::uint64_t World::solver_messages() const { return impl_->solver_messages; }
std::uint64_t World::solver_fallbacks() const { return impl_->solver_fallbacks; }

const DockingStats& World::docking_stats() const { return impl_->stats; }
bool World::exploded() const { return impl_->exploded; }
const std::string& World::explosion() const { return impl_->explosion; }
const Scenario& World::scenario() const { return impl_->sc; }
const Model& World::model() const { return impl_->model; }

void World::canonicalise() { impl_->canonicalise(); }

void World::Impl::canonicalise() {
  // ODE normalises a quaternion on every dBodySetQuaternion, and about one in seven unit quaternions is not a
  // fixed point of that normalisation (it alternates between two neighbours). So: hand each body its current
  // quaternion q once, which leaves the body at N(q), and save q itself. Loading q gives N(q) again, which is
  // exactly what this world now holds.
  //
  // The dock joints are rebuilt as a loader rebuilds them (from each dock's recorded relative pose): ODE keeps a
  // joint's anchors and axes in body frames computed from world coordinates, so a rebuilt joint differs from
  // the original in the last bits. Rebuilding here too gives both worlds the very same joints, in the same order.
  Impl& I = *this;
  if (!I.given_q.empty()) return;  // nothing moved since the last time: already settled
  for (auto& mb : I.mods)
    for (dBodyID b : mb->body) {
      if (!b) continue;
      const Quat q = q4(dBodyGetQuaternion(b));
      const dQuaternion dq = {q[0], q[1], q[2], q[3]};
      dBodySetQuaternion(b, dq);
      I.given_q[b] = q;
    }
  const std::vector<Dock> docks = I.docks;
  for (dJointID j : I.dock_joints) dJointDestroy(j);
  I.dock_joints.clear();
  I.docks.clear();
  for (const Dock& d : docks) {
    I.mods[d.a.module]->face_used[static_cast<int>(d.a.face)] = false;
    I.mods[d.b.module]->face_used[static_cast<int>(d.b.face)] = false;
  }
  for (const Dock& d : docks) I.restore_dock(d);
}

WorldState World::state() const {
  const Impl& I = *impl_;
  WorldState st;
  st.time = I.time;
  st.steps = I.steps;
  st.ode_seed = I.ode_seed;
  st.exploded = I.exploded;
  st.explosion = I.explosion;
  st.docks = I.docks;
  for (const auto& mb : I.mods) {
    ModuleState ms = mb->st;
    for (int i = 0; i < kParts; ++i) {
      if (!mb->body[i] && mb->st.legs && I.driven) ms.bodies[i] = I.wheel_state(*mb, static_cast<Part>(i));
      if (!mb->body[i]) continue;
      ms.bodies[i] = I.body_state(mb->body[i]);
      if (auto g = I.given_q.find(mb->body[i]); g != I.given_q.end()) ms.bodies[i].pose.q = g->second;
    }
    ms.joint_angle = {I.angle(*mb, 0), I.angle(*mb, 1)};
    st.modules.push_back(ms);
  }
  return st;
}

}  // namespace modloco

namespace modloco::detail {
dWorldID WorldAccess::ode_world(World& w) { return w.impl_->world; }
dSpaceID WorldAccess::ode_space(World& w) { return w.impl_->space; }
dSpaceID WorldAccess::env_space(World& w) { return w.impl_->env_space; }
double WorldAccess::wheel_surface_speed(World& w, dGeomID g) {
  const auto* t = static_cast<const GeomTag*>(dGeomGetData(g));
  if (!w.impl_->driven || t->module < 0 || t->part < Part::wheel_left) return 0;
  const ModuleBodies& mb = *w.impl_->mods[t->module];
  return mb.wheel_cmd[t->part == Part::wheel_left ? 0 : 1] * w.impl_->sc.module.wheel_radius;
}
}  // namespace modloco::detail
