// Taking a group out of an assembled world and standing it on the ground without wheels.
#include "modloco/group.hpp"

#include <algorithm>
#include <limits>
#include <map>
#include <queue>
#include <stdexcept>
#include <tuple>

namespace modloco {

std::vector<std::vector<int>> world_groups(const WorldState& w) {
  return groups(static_cast<int>(w.modules.size()), w.docks);
}

WorldState sub_world(const WorldState& w, const std::vector<int>& modules) {
  std::map<int, int> new_id;
  for (int m : modules) {
    if (m < 0 || m >= static_cast<int>(w.modules.size())) throw std::invalid_argument("sub_world: no module " + std::to_string(m));
    if (!new_id.emplace(m, static_cast<int>(new_id.size())).second)
      throw std::invalid_argument("sub_world: module " + std::to_string(m) + " listed twice");
  }
  WorldState g;
  g.time = w.time;
  g.steps = w.steps;
  g.ode_seed = w.ode_seed;
  for (int m : modules) {
    ModuleState ms = w.modules[m];
    ms.id = new_id.at(m);
    g.modules.push_back(ms);
  }
  for (const Dock& d : w.docks) {
    auto a = new_id.find(d.a.module), b = new_id.find(d.b.module);
    if (a == new_id.end() || b == new_id.end()) continue;
    Dock nd = d;
    nd.a.module = a->second;
    nd.b.module = b->second;
    if (nd.a.module > nd.b.module) {
      // a world file keeps the lower id first; swap the ends and invert the relative pose
      std::swap(nd.a, nd.b);
      nd.rel = relative(d.rel, Pose{});
    }
    g.docks.push_back(nd);
  }
  std::sort(g.docks.begin(), g.docks.end(), [](const Dock& x, const Dock& y) {
    return std::tie(x.a.module, x.b.module) < std::tie(y.a.module, y.b.module);
  });
  return g;
}

namespace {
std::map<int, std::vector<int>> adjacency(const WorldState& w, const std::vector<int>& group) {
  std::map<int, std::vector<int>> adj;
  for (int m : group) adj[m];
  for (const Dock& d : w.docks)
    if (adj.count(d.a.module) && adj.count(d.b.module)) {
      adj[d.a.module].push_back(d.b.module);
      adj[d.b.module].push_back(d.a.module);
    }
  for (auto& [m, v] : adj) std::sort(v.begin(), v.end());
  return adj;
}

// breadth-first distances and parents from `from`; the farthest module (lowest id on ties)
int farthest(const std::map<int, std::vector<int>>& adj, int from, std::map<int, int>& parent) {
  std::map<int, int> dist;
  std::queue<int> q;
  dist[from] = 0;
  parent.clear();
  parent[from] = -1;
  q.push(from);
  int best = from;
  while (!q.empty()) {
    const int m = q.front();
    q.pop();
    if (dist[m] > dist[best] || (dist[m] == dist[best] && m < best)) best = m;
    for (int n : adj.at(m))
      if (!dist.count(n)) {
        dist[n] = dist[m] + 1;
        parent[n] = m;
        q.push(n);
      }
  }
  return best;
}
}  // namespace

std::vector<int> longest_path(const WorldState& w, const std::vector<int>& group) {
  if (group.empty()) return {};
  const auto adj = adjacency(w, group);
  std::map<int, int> parent;
  const int start = *std::min_element(group.begin(), group.end());
  const int a = farthest(adj, start, parent);
  const int b = farthest(adj, a, parent);
  std::vector<int> path;
  for (int m = b; m != -1; m = parent.at(m)) path.push_back(m);
  // read it from the end with the lower id, so that the same tree always gives the same order
  if (path.back() < path.front()) std::reverse(path.begin(), path.end());
  return path;
}

std::vector<int> dock_degrees(const WorldState& g) {
  std::vector<int> deg(g.modules.size(), 0);
  for (const Dock& d : g.docks) {
    ++deg.at(d.a.module);
    ++deg.at(d.b.module);
  }
  return deg;
}

bool is_tree(const WorldState& g) {
  const int n = static_cast<int>(g.modules.size());
  if (n == 0 || static_cast<int>(g.docks.size()) != n - 1) return false;
  return groups(n, g.docks).size() == 1;
}

WorldState stand_group(const ModuleParams& m, const WorldState& group) {
  WorldState g = group;
  g.time = 0;
  g.steps = 0;
  g.ode_seed = 0;
  g.exploded = false;
  g.explosion.clear();
  // the lowest box corner and the centre of mass of the boxes
  double zmin = std::numeric_limits<double>::infinity();
  Vec3 com{0, 0, 0};
  double mass = 0;
  for (const ModuleState& ms : g.modules)
    for (Part p : {Part::long_part, Part::short_part}) {
      const BodyState& b = ms.bodies[static_cast<int>(p)];
      const Vec3 h = half_extents(m, p);
      for (int c = 0; c < 8; ++c) {
        const Vec3 corner{(c & 1 ? 1 : -1) * h[0], (c & 2 ? 1 : -1) * h[1], (c & 4 ? 1 : -1) * h[2]};
        zmin = std::min(zmin, (b.pose.pos + rotate(b.pose.q, corner))[2]);
      }
      const double pm = m.density * 8 * h[0] * h[1] * h[2];
      com = com + pm * b.pose.pos;
      mass += pm;
    }
  if (mass <= 0) return g;
  com = (1 / mass) * com;
  const Vec3 shift{-com[0], -com[1], -zmin};
  for (ModuleState& ms : g.modules) {
    ms.legs = false;
    ms.mode = Mode::external;
    ms.mode_time = 0;
    ms.passive = false;
    ms.target = ms.joint_angle;
    ms.wheel_speed = {0, 0};
    ms.bodies[static_cast<int>(Part::wheel_left)] = BodyState{};
    ms.bodies[static_cast<int>(Part::wheel_right)] = BodyState{};
    for (Part p : {Part::long_part, Part::short_part}) {
      BodyState& b = ms.bodies[static_cast<int>(p)];
      b.pose.pos = b.pose.pos + shift;
      b.linvel = {0, 0, 0};
      b.angvel = {0, 0, 0};
    }
  }
  for (Dock& d : g.docks) d.time = 0;
  return g;
}

}  // namespace modloco
