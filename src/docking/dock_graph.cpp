// Connected components of the dock graph by union-find.
#include "modloco/dock_graph.hpp"

#include <algorithm>
#include <numeric>

namespace modloco {

namespace {
int find(std::vector<int>& p, int x) {
  while (p[x] != x) x = p[x] = p[p[x]];
  return x;
}
}  // namespace

std::vector<std::vector<int>> groups(int modules, const std::vector<Dock>& docks) {
  std::vector<int> parent(modules);
  std::iota(parent.begin(), parent.end(), 0);
  for (const Dock& d : docks) {
    const int ra = find(parent, d.a.module), rb = find(parent, d.b.module);
    if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
  }
  std::vector<std::vector<int>> by_root(modules);
  for (int i = 0; i < modules; ++i) by_root[find(parent, i)].push_back(i);
  std::vector<std::vector<int>> out;
  for (auto& g : by_root)
    if (!g.empty()) out.push_back(std::move(g));
  std::stable_sort(out.begin(), out.end(), [](const auto& x, const auto& y) { return x.size() > y.size(); });
  return out;
}

AssemblyMetrics assembly_metrics(int modules, const std::vector<Dock>& docks) {
  AssemblyMetrics m;
  if (modules <= 0) return m;
  const auto gs = groups(modules, docks);
  m.components = static_cast<int>(gs.size());
  m.docks = static_cast<int>(docks.size());
  m.mean_group_size = static_cast<double>(modules) / m.components;
  m.mean_connections_per_module = 2.0 * m.docks / modules;
  m.largest_group = static_cast<int>(gs.front().size());
  int docked_groups = 0, docked_modules = 0;
  for (const auto& g : gs) {
    if (g.size() == 1) ++m.singletons;
    else {
      ++docked_groups;
      docked_modules += static_cast<int>(g.size());
    }
  }
  m.mean_docked_group_size = docked_groups ? static_cast<double>(docked_modules) / docked_groups : 0.0;
  return m;
}

}  // namespace modloco
