// Docking as a contact hook: the engine reports contacts, the seed's tests decide, the engine makes the joint.
#include "docking/docking_hook.hpp"

#include <algorithm>
#include <tuple>

#include "modloco/docking.hpp"

namespace modloco {

void face_world(const Engine& engine, const ModuleParams& mp, int m, Face f, Vec3& c, Vec3& n) {
  const FaceGeometry g = face_geometry(mp, f);
  const BodyState b = engine.body(m, g.part);
  c = compose(b.pose, {g.centre, {1, 0, 0, 0}}).pos;
  n = rotate(b.pose.q, g.normal);
}

bool directly_docked(const std::vector<Dock>& docks, int a, int b) {
  for (const Dock& d : docks)
    if ((d.a.module == a && d.b.module == b) || (d.a.module == b && d.b.module == a)) return true;
  return false;
}

const std::vector<int>& DockingHook::on_contacts(Engine& engine, const Model& model, double time) {
  const Scenario& sc = model.scenario;
  docked_.clear();
  if (!sc.dock.enabled) return docked_;
  todo_ = engine.contacts();
  auto key = [](const ContactReport& c) { return std::tie(c.m1, c.p1, c.m2, c.p2); };
  std::sort(todo_.begin(), todo_.end(), [&](const ContactReport& x, const ContactReport& y) { return key(x) < key(y); });
  todo_.erase(std::unique(todo_.begin(), todo_.end(),
                          [&](const ContactReport& x, const ContactReport& y) { return key(x) == key(y); }),
              todo_.end());
  const bool by_normal = model.face_rule == FaceRule::normal;
  for (const ContactReport& k : todo_) {
    ++stats_.tested;
    const BodyState sa = engine.body(k.m1, static_cast<Part>(k.p1)), sb = engine.body(k.m2, static_cast<Part>(k.p2));
    int fa, fb;
    if (by_normal) {
      // dock.face_rule "normal": the side each part presents to the other along the contact normal; unlike the
      // nearest side to the mean point, it does not flip between two sides when the points lie on an edge
      fa = face_facing(static_cast<Part>(k.p1), rotate(qconj(sa.pose.q), k.normal));
      fb = face_facing(static_cast<Part>(k.p2), rotate(qconj(sb.pose.q), -1.0 * k.normal));
    } else {
      fa = face_at(sc.module, static_cast<Part>(k.p1), relative(sa.pose, {k.point, {1, 0, 0, 0}}).pos);
      fb = face_at(sc.module, static_cast<Part>(k.p2), relative(sb.pose, {k.point, {1, 0, 0, 0}}).pos);
    }
    if (fa < 0 || fb < 0 || engine.face_used(k.m1, static_cast<Face>(fa)) ||
        engine.face_used(k.m2, static_cast<Face>(fb)) || directly_docked(engine.docks(), k.m1, k.m2)) {
      ++stats_.refused_face;
      continue;
    }
    Vec3 c1, n1, c2, n2;
    face_world(engine, sc.module, k.m1, static_cast<Face>(fa), c1, n1);
    face_world(engine, sc.module, k.m2, static_cast<Face>(fb), c2, n2);
    const DockMeasure dm = measure_docking(c1, n1, c2, n2, sc.dock);
    if (!dm.d_ok) ++stats_.refused_d;
    else if (!dm.l_ok) ++stats_.refused_l;
    else if (!dm.delta_ok) ++stats_.refused_delta;
    if (!dm.accepted()) continue;
    ++stats_.accepted;
    Dock d;
    d.a = {k.m1, static_cast<Face>(fa)};
    d.b = {k.m2, static_cast<Face>(fb)};
    d.time = time;
    d.rel = relative(sa.pose, sb.pose);
    engine.add_dock(d, 0.5 * (c1 + c2));
    docked_.push_back(k.m1);
    docked_.push_back(k.m2);
  }
  return docked_;
}

}  // namespace modloco
