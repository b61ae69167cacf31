#include <gtest/gtest.h>

#include "modloco/dock_graph.hpp"

using namespace modloco;

namespace {
Dock dock(int a, int b) {
  Dock d;
  d.a.module = a;
  d.b.module = b;
  return d;
}
}  // namespace

TEST(DockGraph, NoDocksMeansSingletons) {
  const AssemblyMetrics m = assembly_metrics(25, {});
  EXPECT_EQ(m.components, 25);
  EXPECT_DOUBLE_EQ(m.mean_group_size, 1.0);
  EXPECT_DOUBLE_EQ(m.mean_connections_per_module, 0.0);
  EXPECT_EQ(m.singletons, 25);
  EXPECT_EQ(m.largest_group, 1);
}

TEST(DockGraph, ChainsAndSingletons) {
  // 0-1-2 chain, 3-4 pair, 5 alone
  const std::vector<Dock> d = {dock(0, 1), dock(1, 2), dock(3, 4)};
  const AssemblyMetrics m = assembly_metrics(6, d);
  EXPECT_EQ(m.components, 3);
  EXPECT_DOUBLE_EQ(m.mean_group_size, 2.0);
  EXPECT_DOUBLE_EQ(m.mean_connections_per_module, 1.0);
  EXPECT_EQ(m.largest_group, 3);
  EXPECT_EQ(m.singletons, 1);
  EXPECT_DOUBLE_EQ(m.mean_docked_group_size, 2.5);
  const auto g = groups(6, d);
  ASSERT_EQ(g.size(), 3u);
  EXPECT_EQ(g[0], (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(g[1], (std::vector<int>{3, 4}));
  EXPECT_EQ(g[2], (std::vector<int>{5}));
}

TEST(DockGraph, LoopCountsEveryDock) {
  const std::vector<Dock> d = {dock(0, 1), dock(1, 2), dock(0, 2)};
  const AssemblyMetrics m = assembly_metrics(3, d);
  EXPECT_EQ(m.components, 1);
  EXPECT_DOUBLE_EQ(m.mean_connections_per_module, 2.0);
}
