// The MuJoCo 2.2 backend of the engine seam, for the locomotion of an assembled group (docs/mujoco.md). The only
// folder that includes <mujoco/mujoco.h>. MuJoCo compiles a model once, so the modules and docks the World adds
// are kept as a pending description, and the model (MJCF, loaded from memory) is compiled the first time the
// dynamics are needed; modules and docks added after that are refused, and with them docking and wandering.
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>

#include "engine/engine.hpp"

namespace modloco {

namespace {

// MuJoCo's default error handler exits the process and its warnings print to stdout; modloco wants an exception
// and its own count (the World reports solver trouble as ContactStats::solver_messages)
void mujoco_error(const char* msg) { throw std::runtime_error(std::string("MuJoCo: ") + msg); }
void mujoco_warning(const char*) {}
void mujoco_init_once() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = &mujoco_error;
    mju_user_warning = &mujoco_warning;
  });
}

std::string num(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}
std::string vec(const Vec3& v) { return num(v[0]) + " " + num(v[1]) + " " + num(v[2]); }
std::string quat(const Quat& q) { return num(q[0]) + " " + num(q[1]) + " " + num(q[2]) + " " + num(q[3]); }

// the angles (q1, q2) of a rotation R = R(a1, q1) R(a2, q2) about two orthonormal axes (a universal joint)
std::array<double, 2> universal_angles(const Quat& r, const Vec3& a1, const Vec3& a2) {
  const Vec3 a3 = cross(a1, a2);
  const Vec3 ra2 = rotate(r, a2), rta1 = rotate(qconj(r), a1);
  return {std::atan2(dot(ra2, a3), dot(ra2, a2)), std::atan2(dot(rta1, a3), dot(rta1, a1))};
}

// a part of the tree: module m's part p, and how it hangs from its parent
struct Node {
  int module = 0;
  Part part = Part::long_part;
  int parent = -1;             // node index; -1: the root, on a free joint
  Pose zero;                   // the part in its parent's frame with the joint angles zero
  std::array<Vec3, 2> axis{};  // the two hinges' axes in the part's frame (first one fixed in the parent)
  Vec3 anchor{0, 0, 0};        // the hinges' common point in the part's frame (m)
  double range = 0;            // hinge stops, +- (rad)
  double frictionloss = 0;     // dock: the holding torque (N m), 0 for a module joint
  bool motor = false;          // the module's joint: two motors (joint equalities)
  double sign = 1;             // the module joint's angle of an axis is sign times its hinge's coordinate
  bool reversed = false;       // the long part hangs from the short one: hinges pitch then yaw
  std::vector<int> children;
};

}  // namespace

class MujocoEngine final : public Engine {
 public:
  explicit MujocoEngine(const Model& m) : model(m) { mujoco_init_once(); }
  ~MujocoEngine() override {
    if (data) mj_deleteData(data);
    if (mjm) mj_deleteModel(mjm);
  }
  MujocoEngine(const MujocoEngine&) = delete;
  MujocoEngine& operator=(const MujocoEngine&) = delete;

  int add_module(bool legs) override {
    if (mjm) refuse("a module");
    if (legs)
      throw std::invalid_argument("world.engine \"mujoco\": modules with wheels are not modelled (locomotion groups "
                                  "have none; assembly and wandering run on ODE)");
    pending.push_back({});
    pending.back()[0] = {canonical(Part::long_part), {0, 0, 0}, {0, 0, 0}};
    pending.back()[1] = {canonical(Part::short_part), {0, 0, 0}, {0, 0, 0}};
    return static_cast<int>(pending.size()) - 1;
  }

  void place(int m, const Pose& pose) override {
    editable();
    for (int i = 0; i < 2; ++i) pending.at(m)[i].pose = compose(pose, canonical(static_cast<Part>(i)));
  }
  void move(int m, const Pose& shift) override {
    editable();
    for (int i = 0; i < 2; ++i) pending.at(m)[i].pose = compose(shift, pending.at(m)[i].pose);
  }
  int module_count() const override { return static_cast<int>(pending.size()); }
  bool legs(int) const override { return false; }

  BodyState body(int m, Part p) const override {
    const int i = static_cast<int>(p);
    if (i >= 2 || m < 0 || m >= module_count())
      throw std::out_of_range("module " + std::to_string(m) + " has no wheels");
    if (!mjm) return pending[m][i];
    return body_state(body_id[m][i]);
  }
  void saved_bodies(int m, std::array<BodyState, kParts>& out) const override {
    for (int i = 0; i < 2; ++i) out[i] = body(m, static_cast<Part>(i));
  }
  void load_bodies(int m, const std::array<BodyState, kParts>& bodies) override {
    editable();
    for (int i = 0; i < 2; ++i) pending.at(m)[i] = bodies[i];
  }
  void moved() override {}

  double joint_angle(int m, int axis) const override {
    build();
    const Node& n = nodes[joint_node.at(m)];
    return n.sign * data->qpos[mjm->jnt_qposadr[hinge_of(m, axis)]];
  }
  double joint_rate(int m, int axis) const override {
    build();
    const Node& n = nodes[joint_node.at(m)];
    return n.sign * data->qvel[mjm->jnt_dofadr[hinge_of(m, axis)]];
  }
  double motor_torque(int m, int axis) const override {
    build();
    const Node& n = nodes[joint_node.at(m)];
    return n.sign * torque.at(m).at(axis);
  }
  double wheel_rate(int, int) const override { return 0; }
  bool touches_ground(int m, Part p) const override { return on_ground.at(m).at(static_cast<int>(p)); }
  bool touches_module(int m, Part p) const override { return on_module.at(m).at(static_cast<int>(p)); }

  // ODE's joint motor is a velocity constraint kp (target - angle) bounded by motor_fmax; here a joint equality
  // constraint with the same law (xml()), switched off when passive. MuJoCo's equalities have no force bound, so
  // motor_fmax is not applied (docs/mujoco.md, "Motors")
  void actuate(int m, const Actuation& a) override {
    build();
    for (int axis = 0; axis < 2; ++axis) {
      const int e = actuator_of(m, axis);
      const mjtByte on = a.passive ? 0 : 1;
      if (mjm->eq_active[e] != on) {
        mjm->eq_active[e] = on;
        rows_stale = true;  // the step's constraint rows were made by mj_step1 without (or with) this one
      }
      // the target in the hinge's own coordinate, whose sign the module joint may flip (reversed)
      mjm->eq_data[mjNEQDATA * e] = nodes[joint_node[m]].sign * a.target[axis];
    }
  }
  double wheel_command(int, int) const override { return 0; }

  // the contacts of this step were found by the last mj_step1 (at the build, or at the end of the last
  // integrate()), at the poses the step starts from: the collision pass only reads them
  void collide() override {
    build();
    stats = {};
    touching_.clear();
    reports.clear();
    for (auto& g : on_ground) g = {};
    for (auto& g : on_module) g = {};
    std::set<std::pair<int, int>> env_pairs;
    std::map<std::tuple<int, int, int, int>, std::pair<Vec3, int>> box_pairs;
    for (int i = 0; i < data->ncon; ++i) {
      const mjContact& c = data->contact[i];
      stats.max_depth = std::max(stats.max_depth, -static_cast<double>(c.dist));
      const int b1 = mjm->geom_bodyid[c.geom1], b2 = mjm->geom_bodyid[c.geom2];
      const auto [m1, p1] = part_of(b1);
      const auto [m2, p2] = part_of(b2);
      if (m1 < 0 || m2 < 0) {
        const int mm = m1 < 0 ? m2 : m1, pp = m1 < 0 ? p2 : p1;
        on_ground[mm][pp] = true;
        env_pairs.insert({c.geom1, c.geom2});
        continue;
      }
      on_module[m1][p1] = on_module[m2][p2] = true;
      auto key = m1 < m2 ? std::tuple{m1, p1, m2, p2} : std::tuple{m2, p2, m1, p1};
      auto& [sum, n] = box_pairs[key];
      sum = sum + Vec3{c.pos[0], c.pos[1], c.pos[2]};
      ++n;
    }
    stats.ground_box_pairs = static_cast<int>(env_pairs.size());
    for (const auto& [k, v] : box_pairs) {
      const auto [m1, p1, m2, p2] = k;
      touching_.emplace_back(m1, m2);
      reports.push_back({m1, p1, m2, p2, (1.0 / v.second) * v.first});
    }
  }
  const std::vector<ContactReport>& contacts() const override { return reports; }
  const ContactStats& contact_stats() const override { return stats; }
  const std::vector<std::pair<int, int>>& touching() const override { return touching_; }

  void integrate() override {
    build();
    int before = 0;
    for (const mjWarningStat& w : data->warning) before += w.number;
    if (rows_stale) {
      mj_step1(mjm, data);  // a motor switched on or off: make the step's constraint rows again
      rows_stale = false;
    }
    retarget();
    mj_step2(mjm, data);
    record_torques();
    wall_within_reach();
    mj_step1(mjm, data);  // the next step's kinematics and contacts, which body() and collide() then read
    int after = 0;
    for (const mjWarningStat& w : data->warning) after += w.number;
    // a warning (bad accelerations, which make MuJoCo reset the state; contact or constraint buffers full) is
    // the solver trouble that ODE reports as a message
    stats.solver_messages += after - before;
    messages += static_cast<std::uint64_t>(after - before);
  }

  void add_dock(const Dock& d, const Vec3&) override {
    if (mjm) refuse("a dock");
    // the dock's zero angles are the pose its two parts have now; a restored dock is made at its recorded pose
    Dock nd = d;
    const Pose pa = pending.at(d.a.module)[static_cast<int>(face_geometry(sc.module, d.a.face).part)].pose;
    const Pose pb = pending.at(d.b.module)[static_cast<int>(face_geometry(sc.module, d.b.face).part)].pose;
    nd.rel = relative(pa, pb);
    restore_dock(nd);
  }
  void restore_dock(const Dock& d) override {
    if (mjm) refuse("a dock");
    if (face_used(d.a.module, d.a.face) || face_used(d.b.module, d.b.face))
      throw std::invalid_argument("dock: face already docked");
    docks_.push_back(d);
  }
  const std::vector<Dock>& docks() const override { return docks_; }
  bool face_used(int m, Face f) const override {
    for (const Dock& d : docks_)
      if ((d.a.module == m && d.a.face == f) || (d.b.module == m && d.b.face == f)) return true;
    return false;
  }
  void pin(int m) override {
    if (mjm) refuse("a pin");
    pinned.insert(m);
  }
  // the perturbations of on-line learning (modloco learn --perturb): gravity and masses are fields of the
  // compiled model, changed in place; a ground box would need a new model, so rough ground stays on ODE
  void set_gravity(const Vec3& g) override {
    build();
    for (int k = 0; k < 3; ++k) mjm->opt.gravity[k] = g[k];
  }
  void scale_mass(int m, double factor) override {
    build();
    for (int i = 0; i < 2; ++i) {
      const int b = body_id.at(static_cast<std::size_t>(m))[i];
      mjm->body_mass[b] *= factor;
      for (int k = 0; k < 3; ++k) mjm->body_inertia[3 * b + k] *= factor;
    }
    mj_setConst(mjm, data);  // the quantities MuJoCo derives from masses (subtree masses, the mass matrix's scale)
  }
  void add_ground_box(const Vec3&, const Vec3&) override {
    throw std::logic_error("world.engine \"mujoco\": no ground boxes (rough ground) in a compiled model; use the "
                           "ODE engine for --perturb rough");
  }

  std::optional<std::pair<int, std::string>> unsound_body() const override {
    build();
    for (int m = 0; m < module_count(); ++m)
      for (int i = 0; i < 2; ++i) {
        if (const std::string why = unsound(body_state(body_id[m][i]), sc.world); !why.empty()) return std::pair{m, why};
      }
    return std::nullopt;
  }

  // MuJoCo's state is its joint coordinates: nothing to settle (a MuJoCo world is not saved to continue bit for
  // bit; docs/mujoco.md)
  void canonicalise() override {}

  Overlap deepest_overlap() const override {
    build();
    Overlap o;
    for (int i = 0; i < data->ncon; ++i) {
      const mjContact& c = data->contact[i];
      if (-c.dist <= o.depth) continue;
      auto [m1, p1] = part_of(mjm->geom_bodyid[c.geom1]);
      auto [m2, p2] = part_of(mjm->geom_bodyid[c.geom2]);
      if (m1 < 0) std::swap(m1, m2), std::swap(p1, p2);
      o = {-c.dist, m1, static_cast<Part>(p1), m2, static_cast<Part>(m2 < 0 ? 0 : p2)};
    }
    return o;
  }

  int body_count() const override { return 2 * module_count(); }
  double module_mass(int m) const override {
    if (m < 0 || m >= module_count()) throw std::out_of_range("no module " + std::to_string(m));
    if (!mjm) return body_mass(sc.module);
    return mjm->body_mass[body_id[m][0]] + mjm->body_mass[body_id[m][1]];
  }
  std::pair<Vec3, double> mass_moment(const std::vector<int>& list) const override {
    Vec3 sum{0, 0, 0};
    double total = 0;
    for (int m : list)
      for (int i = 0; i < 2; ++i) {
        const double pm = mass_of(m, i);
        sum = sum + pm * body(m, static_cast<Part>(i)).pose.pos;
        total += pm;
      }
    return {sum, total};
  }

  std::uint64_t random_state() const override { return 0; }  // MuJoCo's step draws no random numbers
  void set_random_state(std::uint64_t) override {}
  std::uint64_t solver_messages() const override { return messages; }
  std::uint64_t solver_fallbacks() const override { return 0; }

  /// the MJCF the group compiles to (for the tests and docs/mujoco.md)
  std::string mjcf() const {
    plan();
    return xml();
  }

 private:
  const Model& model;
  const Scenario& sc = model.scenario;
  std::vector<std::array<BodyState, 2>> pending;  // every part's state until the model is built
  std::vector<Dock> docks_;
  std::set<int> pinned;
  // the compiled model; built lazily by const readers too
  mutable mjModel* mjm = nullptr;
  mutable mjData* data = nullptr;
  mutable std::vector<Node> nodes;
  mutable std::vector<std::array<int, 2>> node_of;  // module, part -> node
  mutable std::vector<int> joint_node;              // module -> the node that carries its joint (long or short)
  mutable std::vector<std::array<int, 2>> body_id;  // module, part -> MuJoCo body
  mutable std::vector<std::array<int, 2>> hinge;    // module -> its joint's hinges, yaw and pitch
  mutable std::vector<std::array<int, 2>> motor;    // module -> the equality constraints (motors) of those hinges
  mutable std::vector<std::array<double, 2>> torque;  // module -> the motors' torques in the last step (N m)
  bool rows_stale = false;
  mutable std::vector<int> wall_geoms;  // the arena's wall boxes
  mutable bool wall_on = true;
  mutable std::vector<std::pair<int, int>> part_of_body;  // MuJoCo body -> (module, part); (-1, 0) for the world
  mutable std::vector<std::array<bool, 2>> on_ground, on_module;
  std::vector<ContactReport> reports;
  std::vector<std::pair<int, int>> touching_;
  ContactStats stats;
  std::uint64_t messages = 0;

  [[noreturn]] static void refuse(const std::string& what) {
    throw std::logic_error("world.engine \"mujoco\": " + what +
                           " cannot be added once the model is compiled (the group's modules and docks must all "
                           "exist before the first step; docking and wandering run on ODE)");
  }
  void editable() const {
    if (mjm) throw std::logic_error("world.engine \"mujoco\": bodies cannot be moved once the model is compiled");
  }

  double mass_of(int m, int i) const {
    if (mjm) return mjm->body_mass[body_id[m][i]];
    const Vec3 h = half_extents(sc.module, static_cast<Part>(i));
    return sc.module.density * 8 * h[0] * h[1] * h[2];
  }
  int hinge_of(int m, int axis) const { return hinge.at(m).at(axis); }
  int actuator_of(int m, int axis) const { return motor.at(m).at(axis); }  // the motor's equality constraint
  std::pair<int, int> part_of(int b) const { return part_of_body[b]; }

  // the long part at the origin at its resting height, as the ODE backend's canonical pose without wheels
  Pose canonical(Part p) const {
    const ModuleParams& m = sc.module;
    const double z = m.height / 2;
    if (p == Part::long_part) return {{0, 0, z}, {1, 0, 0, 0}};
    return {{(m.long_length + m.short_length) / 2, 0, z}, {1, 0, 0, 0}};
  }

  BodyState body_state(int b) const {
    BodyState s;
    s.pose.pos = {data->xpos[3 * b], data->xpos[3 * b + 1], data->xpos[3 * b + 2]};
    s.pose.q = {data->xquat[4 * b], data->xquat[4 * b + 1], data->xquat[4 * b + 2], data->xquat[4 * b + 3]};
    mjtNum v[6];
    mj_objectVelocity(mjm, data, mjOBJ_BODY, b, v, 0);  // (angular, linear) at the body's origin, world frame
    s.angvel = {v[0], v[1], v[2]};
    s.linvel = {v[3], v[4], v[5]};
    return s;
  }

  // the tree of parts: each module's joint and each dock an edge, walked breadth first from module 0's long part
  // (or a pinned module's); a dock that closes a loop cannot be a joint of a tree and is refused
  void plan() const {
    nodes.clear();
    const int n = module_count();
    node_of.assign(n, {-1, -1});
    joint_node.assign(n, -1);
    if (n == 0) return;
    struct Edge {
      int m1, p1, m2, p2;
      int dock;  // -1: the module's joint
    };
    std::vector<Edge> edges;
    for (int m = 0; m < n; ++m) edges.push_back({m, 0, m, 1, -1});
    for (std::size_t k = 0; k < docks_.size(); ++k) {
      const Dock& d = docks_[k];
      edges.push_back({d.a.module, static_cast<int>(face_geometry(sc.module, d.a.face).part), d.b.module,
                       static_cast<int>(face_geometry(sc.module, d.b.face).part), static_cast<int>(k)});
    }
    std::vector<bool> used(edges.size(), false);
    auto add_root = [&](int m) {
      node_of[m][0] = static_cast<int>(nodes.size());
      Node r;
      r.module = m;
      r.zero = pending[m][0].pose;  // a pinned root stays there; a free root's joint starts there
      nodes.push_back(r);
    };
    add_root(pinned.empty() ? 0 : *pinned.begin());
    for (std::size_t head = 0; head < nodes.size() || nodes.size() < static_cast<std::size_t>(2 * n); ++head) {
      if (head == nodes.size()) {
        // a part of another group (not docked to the first): its own root
        for (int m = 0; m < n; ++m)
          if (node_of[m][0] < 0 && node_of[m][1] < 0) {
            add_root(m);
            break;
          }
      }
      const int pm = nodes[head].module, pp = static_cast<int>(nodes[head].part);
      for (std::size_t e = 0; e < edges.size(); ++e) {
        if (used[e]) continue;
        const Edge& ed = edges[e];
        const bool forward = ed.m1 == pm && ed.p1 == pp, backward = ed.m2 == pm && ed.p2 == pp;
        if (!forward && !backward) continue;
        used[e] = true;
        const int cm = forward ? ed.m2 : ed.m1, cp = forward ? ed.p2 : ed.p1;
        if (node_of[cm][cp] >= 0)
          throw std::invalid_argument("world.engine \"mujoco\": the group's docks form a loop (module " +
                                      std::to_string(cm) + "); MuJoCo's joints make a tree");
        Node c;
        c.module = cm;
        c.part = static_cast<Part>(cp);
        c.parent = static_cast<int>(head);
        if (ed.dock < 0) hang_joint(c, forward);
        else hang_dock(c, docks_[ed.dock], forward);
        node_of[cm][cp] = static_cast<int>(nodes.size());
        nodes[head].children.push_back(static_cast<int>(nodes.size()));
        if (ed.dock < 0) joint_node[cm] = static_cast<int>(nodes.size());
        nodes.push_back(c);
      }
    }
  }

  // the module's universal joint: yaw (z) fixed in the long part, then pitch (y) fixed in the short one, at the
  // middle of the long part's front face; when the long part hangs from the short one the same joint is the
  // pitch then the yaw, each turned the other way. ODE's universal angles turn the long part against the short
  // one: the hinge that turns the short part by q reads -q there, so the long-parent hinges read with sign -1.
  void hang_joint(Node& c, bool long_is_parent) const {
    const ModuleParams& m = sc.module;
    const Vec3 anchor_long{m.long_length / 2, 0, 0};
    const Pose short_in_long{{(m.long_length + m.short_length) / 2, 0, 0}, {1, 0, 0, 0}};
    c.range = m.joint_limit;
    c.motor = true;
    if (long_is_parent) {
      c.zero = short_in_long;
      c.axis = {Vec3{0, 0, 1}, Vec3{0, 1, 0}};
      c.anchor = relative(short_in_long, {anchor_long, {1, 0, 0, 0}}).pos;
      c.sign = -1;
    } else {
      c.zero = relative(short_in_long, Pose{});
      c.axis = {Vec3{0, 1, 0}, Vec3{0, 0, 1}};
      c.anchor = anchor_long;
      c.reversed = true;
      c.sign = 1;
    }
  }

  // a dock: ODE's universal joint about the two tangents of a's face (the first fixed in a's part, the second in
  // b's), with the seed's stops, and its holding motor (velocity 0, dock.fmax) as the hinges' dry friction
  void hang_dock(Node& c, const Dock& d, bool a_is_parent) const {
    const FaceGeometry ga = face_geometry(sc.module, d.a.face), gb = face_geometry(sc.module, d.b.face);
    int k = 0;
    for (int i = 0; i < 3; ++i)
      if (ga.normal[i] != 0) k = i;
    Vec3 t1{0, 0, 0}, t2{0, 0, 0};
    t1[(k + 1) % 3] = 1;
    t2[(k + 2) % 3] = 1;
    // the anchor in a's frame: between the two face centres (as ODE's restore_dock)
    const Vec3 anchor_a = 0.5 * (ga.centre + compose(d.rel, {gb.centre, {1, 0, 0, 0}}).pos);
    c.range = sc.dock.stop;
    c.frictionloss = sc.dock.fmax;
    if (a_is_parent) {
      // b hangs from a: b's frame at zero is d.rel
      c.zero = d.rel;
      const Quat ib = qconj(d.rel.q);
      c.axis = {rotate(ib, t1), rotate(ib, t2)};
      c.anchor = relative(d.rel, {anchor_a, {1, 0, 0, 0}}).pos;
    } else {
      c.zero = relative(d.rel, Pose{});
      c.axis = {t2, t1};
      c.anchor = anchor_a;
    }
  }

  // ODE's contact softness as MuJoCo's: ERP e at step h closes a gap at e per step (a time constant h / e),
  // critically damped; CFM 1e-5 is a nearly hard contact, so the impedance is near 1 (kContactImpedance). MuJoCo
  // needs the time constant >= 2 steps.
  std::string contact_solref() const {
    const double h = model.step;
    const double tc = std::max(2 * h, h / std::max(1e-9, sc.world.contact_erp));
    return num(tc) + " 1";
  }

  std::string body_xml(int i) const {
    const Node& n = nodes[i];
    const int m = n.module;
    const Vec3 h = half_extents(sc.module, n.part);
    std::ostringstream o;
    const std::string name = "m" + std::to_string(m) + "p" + std::to_string(static_cast<int>(n.part));
    o << "<body name='" << name << "' pos='" << vec(n.zero.pos) << "' quat='" << quat(n.zero.q) << "'>";
    if (n.parent < 0 && !pinned.count(m)) o << "<freejoint name='" << name << "free'/>";
    if (n.parent >= 0)
      for (int k = 0; k < 2; ++k)
        o << "<joint name='" << name << "h" << k << "' type='hinge' axis='" << vec(n.axis[k]) << "' pos='"
          << vec(n.anchor) << "' limited='true' range='" << num(-n.range) << " " << num(n.range)
          << "' frictionloss='" << num(n.frictionloss) << "'/>";
    o << "<geom type='box' size='" << vec(h) << "' density='" << num(sc.module.density) << "'/>";
    for (int c : n.children) o << body_xml(c);
    o << "</body>";
    return o.str();
  }

  std::string xml() const {
    const WorldParams& w = sc.world;
    std::ostringstream o;
    o << "<mujoco model='modloco'>";
    o << "<compiler angle='radian' inertiafromgeom='true'/>";
    o << "<size njmax='" << 200 + 120 * module_count() << "' nconmax='" << 50 + 40 * module_count() << "'/>";
    o << "<option timestep='" << num(model.step) << "' gravity='0 0 " << num(-w.gravity)
      << "' integrator='Euler' cone='" << w.mujoco_cone << "' solver='Newton' iterations='50' tolerance='1e-8'/>";
    o << "<default><geom condim='3' friction='" << num(w.mu_body) << " 0 0' solref='" << contact_solref()
      << "' solimp='" << num(kContactImpedance) << " " << num(kContactImpedance) << " 0.001'/>"
      << "<joint solreflimit='" << num(2 * model.step) << " 1' solimplimit='" << num(kStopImpedance) << " "
      << num(kStopImpedance) << " 0.001' damping='0'/></default>";
    o << "<worldbody><geom name='ground' type='plane' size='0 0 1'/>";
    const int segs = w.wall_segments;
    const double r = w.arena_radius, t = 0.02, hgt = w.wall_height;
    const double len = 2 * (r + t) * std::tan(kPi / segs) * 1.02;
    for (int i = 0; i < segs; ++i) {
      const double a = 2 * kPi * i / segs;
      o << "<geom type='box' size='" << vec({t / 2, len / 2, hgt / 2}) << "' pos='"
        << vec({(r + t / 2) * std::cos(a), (r + t / 2) * std::sin(a), hgt / 2}) << "' quat='"
        << quat(qaxis({0, 0, 1}, a)) << "'/>";
    }
    for (std::size_t i = 0; i < nodes.size(); ++i)
      if (nodes[i].parent < 0) o << body_xml(static_cast<int>(i));
    // ODE's rule: the two parts of one module never collide, nor do two docked parts. MuJoCo's own filter (parent
    // and child) leaves them colliding when the parent is welded to the world (a pinned module)
    o << "</worldbody><contact>";
    auto exclude = [&](int m1, int p1, int m2, int p2) {
      o << "<exclude body1='m" << m1 << "p" << p1 << "' body2='m" << m2 << "p" << p2 << "'/>";
    };
    for (int m = 0; m < module_count(); ++m) exclude(m, 0, m, 1);
    for (const Dock& d : docks_)
      exclude(d.a.module, static_cast<int>(face_geometry(sc.module, d.a.face).part), d.b.module,
              static_cast<int>(face_geometry(sc.module, d.b.face).part));
    o << "</contact><equality>";
    // ODE's motor, a velocity constraint kp (target - angle), as a joint equality: its reference acceleration
    // -B (v - kp (target - q)) brings the hinge to the commanded speed within about a step (B = 1/h), solved with
    // the contacts and docks (docs/mujoco.md, "Motors"). MuJoCo's direct solref (-k, -b) gives k = -solref[0] /
    // d^2 and b = -solref[1] / d with the constant impedance d, and the reference acceleration -k d r - b v.
    const double d = kMotorImpedance, rate = 1 / model.step;
    for (int m = 0; m < module_count(); ++m)
      for (int k = 0; k < 2; ++k) {
        const Node& n = nodes[joint_node[m]];
        const std::string name = "m" + std::to_string(m) + "p" + std::to_string(static_cast<int>(n.part));
        o << "<joint name='" << name << "a" << k << "' joint1='" << name << "h" << (n.reversed ? 1 - k : k)
          << "' polycoef='0 1 0 0 0' solref='" << num(-rate * sc.module.kp * d) << " " << num(-rate * d)
          << "' solimp='" << num(d) << " " << num(d) << " 0.001'/>";
      }
    o << "</equality></mujoco>";
    return o.str();
  }

  // MuJoCo's impedance d of a soft constraint: the share of the constraint's reference acceleration it reaches in a
  // step (the rest, 1 - d, of the unconstrained acceleration leaks through). ODE's constraints at CFM 1e-5 are
  // nearly hard, and the parts are light (a short part's inertia about its joint 1.3e-6 kg m^2), so a small leak
  // is a large motion: at MuJoCo's default 0.9-0.95 the docks bent up to 0.36 rad past their 0.01 rad stops and a
  // resting chain4 stood up to 0.14 mm lower than on ODE (docs/mujoco.md, "Constraints").
  static constexpr double kMotorImpedance = 0.99;
  static constexpr double kContactImpedance = 0.99;
  static constexpr double kStopImpedance = 0.999;
  mutable std::vector<std::array<int, 2>> eq_motor;  // equality constraint -> (module, axis)

  // mj_step1 made the motors' constraint rows with the targets of the step before: their violations q - target
  // with this step's targets, and the reference accelerations again
  void retarget() {
    for (int i = 0; i < data->ne; ++i) {
      if (data->efc_type[i] != mjCNSTR_EQUALITY) continue;
      const int e = data->efc_id[i];
      const int adr = mjm->jnt_qposadr[mjm->eq_obj1id[e]];
      data->efc_pos[i] = data->qpos[adr] - mjm->qpos0[adr] - mjm->eq_data[mjNEQDATA * e];
    }
    mj_referenceConstraint(mjm, data);
  }
  // ODE's rule (docs/performance.md, "The wall only within reach"): the wall's boxes take part in the collision
  // pass only while some part comes within kWallReach (0.5 m) of world.arena_radius. Every box lies beyond the
  // plane of its inner face, arena_radius from the centre, so a part inside that radius touches none of them. The parts' positions of
  // the last kinematics pass are at most one step old, far inside the 0.5 m. A geom with contype and conaffinity 0
  // is left out of MuJoCo's pair search, which otherwise tests every part against the 72 boxes of the world body.
  void wall_within_reach() const {
    const ModuleParams& mp = sc.module;
    const double reach = std::hypot(mp.long_length, mp.width, mp.height) / 2;
    bool near = false;
    for (const auto& parts : body_id)
      for (int b : parts) near = near || std::hypot(data->xpos[3 * b], data->xpos[3 * b + 1]) + reach >
                                            sc.world.arena_radius - kWallReach;
    if (near == wall_on) return;
    wall_on = near;
    for (int g : wall_geoms) mjm->geom_contype[g] = mjm->geom_conaffinity[g] = near ? 1 : 0;
  }
  void record_torques() {
    for (auto& t : torque) t = {0.0, 0.0};
    for (int i = 0; i < data->ne; ++i) {
      if (data->efc_type[i] != mjCNSTR_EQUALITY) continue;
      const auto [m, k] = eq_motor[data->efc_id[i]];
      if (m >= 0) torque[m][k] = data->efc_force[i];
    }
  }

  void build() const {
    if (mjm) return;
    plan();
    const std::string text = xml();
    auto vfs = std::make_unique<mjVFS>();
    mj_defaultVFS(vfs.get());
    const char* file = "modloco.xml";
    if (mj_makeEmptyFileVFS(vfs.get(), file, static_cast<int>(text.size())) != 0)
      throw std::runtime_error("MuJoCo: cannot make the model's in-memory file");
    std::memcpy(vfs->filedata[mj_findFileVFS(vfs.get(), file)], text.data(), text.size());
    char err[1000] = "";
    mjModel* mm = mj_loadXML(file, vfs.get(), err, sizeof err);
    mj_deleteVFS(vfs.get());
    if (!mm) throw std::runtime_error(std::string("MuJoCo: the group's model does not compile: ") + err);
    mjm = mm;
    data = mj_makeData(mjm);
    const int n = module_count();
    body_id.assign(n, {-1, -1});
    hinge.assign(n, {-1, -1});
    motor.assign(n, {-1, -1});
    torque.assign(n, {0.0, 0.0});
    eq_motor.assign(mjm->neq, {-1, -1});
    part_of_body.assign(mjm->nbody, {-1, 0});
    on_ground.assign(n, {});
    on_module.assign(n, {});
    for (int m = 0; m < n; ++m) {
      for (int p = 0; p < 2; ++p) {
        const std::string name = "m" + std::to_string(m) + "p" + std::to_string(p);
        body_id[m][p] = mj_name2id(mjm, mjOBJ_BODY, name.c_str());
        part_of_body[body_id[m][p]] = {m, p};
      }
      const Node& jn = nodes[joint_node[m]];
      const std::string name = "m" + std::to_string(m) + "p" + std::to_string(static_cast<int>(jn.part));
      for (int k = 0; k < 2; ++k) {
        // axis k of the module (0 yaw, 1 pitch) is hinge k, or hinge 1 - k when the joint is reversed
        hinge[m][k] = mj_name2id(mjm, mjOBJ_JOINT, (name + "h" + std::to_string(jn.reversed ? 1 - k : k)).c_str());
        motor[m][k] = mj_name2id(mjm, mjOBJ_EQUALITY, (name + "a" + std::to_string(k)).c_str());
        eq_motor[motor[m][k]] = {m, k};
      }
    }
    set_state();
    for (int g = 0; g < mjm->ngeom; ++g)
      if (mjm->geom_bodyid[g] == 0 && mjm->geom_type[g] == mjGEOM_BOX) wall_geoms.push_back(g);
    mj_forward(mjm, data);
    wall_within_reach();
    mj_step1(mjm, data);
  }

  // the pending bodies' states as joint coordinates: each root's free joint, each edge's two angles and rates
  void set_state() const {
    for (const Node& n : nodes) {
      const BodyState& s = pending[n.module][static_cast<int>(n.part)];
      const int b = body_id[n.module][static_cast<int>(n.part)];
      if (n.parent < 0) {
        if (pinned.count(n.module)) continue;
        const int j = mjm->body_jntadr[b];
        mjtNum* q = data->qpos + mjm->jnt_qposadr[j];
        mjtNum* v = data->qvel + mjm->jnt_dofadr[j];
        for (int k = 0; k < 3; ++k) q[k] = s.pose.pos[k], v[k] = s.linvel[k];
        for (int k = 0; k < 4; ++k) q[3 + k] = s.pose.q[k];
        const Vec3 wl = rotate(qconj(s.pose.q), s.angvel);  // a free joint's rotation rate is in the body's frame
        for (int k = 0; k < 3; ++k) v[3 + k] = wl[k];
        continue;
      }
      const Node& p = nodes[n.parent];
      const BodyState& ps = pending[p.module][static_cast<int>(p.part)];
      const Quat r = qmul(qconj(n.zero.q), qmul(qconj(ps.pose.q), s.pose.q));
      // a joint past its stops (the shipped groups' docks sit up to 0.1 rad past the seed's +-0.01, which ODE's soft
      // stops allowed when they were stood) starts at its stop: MuJoCo's limit would throw the part back
      std::array<double, 2> q = universal_angles(r, n.axis[0], n.axis[1]);
      for (double& x : q) x = std::clamp(x, -n.range, n.range);
      // the rates: the relative spin along the first axis (in the parent) and the second (in the part)
      const Vec3 w = s.angvel - ps.angvel;
      const Vec3 a1 = rotate(qmul(ps.pose.q, n.zero.q), n.axis[0]), a2 = rotate(s.pose.q, n.axis[1]);
      const std::array<double, 2> rate{dot(w, a1), dot(w, a2)};
      const int j = mjm->body_jntadr[b];
      for (int k = 0; k < 2; ++k) {
        data->qpos[mjm->jnt_qposadr[j + k]] = q[k];
        data->qvel[mjm->jnt_dofadr[j + k]] = rate[k];
      }
    }
  }
};

std::unique_ptr<Engine> make_mujoco_engine(const Model& model) { return std::make_unique<MujocoEngine>(model); }

std::string mujoco_model_xml(const Engine& engine) {
  return dynamic_cast<const MujocoEngine&>(engine).mjcf();
}

}  // namespace modloco
