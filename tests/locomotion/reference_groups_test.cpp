// The reference groups shipped in data/groups/ (issue 4): the 8-module chain of the seed's Fig 4.1 and its half,
// the 4-module group of Fig 4.2, and the study set of twelve trees (issue 18), all made by modloco's own assembly
// with the commands in data/groups/README.md.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/cli_run.hpp"
#include "modloco/files.hpp"
#include "modloco/group.hpp"
#include "modloco/locomotion.hpp"
#include "modloco/world_file.hpp"

using namespace modloco;
using modloco::test::run_cli;
using modloco::test::scratch;
using modloco::test::slurp;

namespace {
const std::string kGroups = std::string(MODLOCO_SOURCE_DIR) + "/data/groups/";

WorldState load(const std::string& name) { return load_world_file(kGroups + name); }

// a chain numbered along its length: module i docked to i + 1 and to nothing else, so the ends have one
// neighbour and every other module two
void expect_numbered_chain(const WorldState& g, int n) {
  ASSERT_EQ(static_cast<int>(g.modules.size()), n);
  ASSERT_EQ(static_cast<int>(g.docks.size()), n - 1);
  EXPECT_TRUE(is_tree(g));
  for (int i = 0; i + 1 < n; ++i) {
    EXPECT_EQ(g.docks[i].a.module, i);
    EXPECT_EQ(g.docks[i].b.module, i + 1);
  }
  const std::vector<int> deg = dock_degrees(g);
  EXPECT_EQ(std::count(deg.begin(), deg.end(), 1), 2);
  EXPECT_EQ(std::count(deg.begin(), deg.end(), 2), n - 2);
  EXPECT_EQ(deg.front(), 1);
  EXPECT_EQ(deg.back(), 1);
}

// stood as `modloco group` leaves a group: no wheels, every module holding its joints (mode 2), at rest
void expect_stood_without_wheels(const WorldState& g) {
  double zmin = 1;
  for (const ModuleState& m : g.modules) {
    EXPECT_FALSE(m.legs) << "module " << m.id;
    EXPECT_EQ(m.mode, Mode::external) << "module " << m.id;
    for (Part p : {Part::long_part, Part::short_part}) {
      const BodyState& b = m.bodies[static_cast<int>(p)];
      EXPECT_EQ(b.linvel, (Vec3{0, 0, 0}));
      EXPECT_EQ(b.angvel, (Vec3{0, 0, 0}));
      zmin = std::min(zmin, b.pose.pos[2]);
    }
  }
  EXPECT_GT(zmin, 0);  // above the ground, not in it
  Scenario s;
  s.world.solver = "step";
  World w(s, g);
  EXPECT_EQ(w.body_count(), 2 * static_cast<int>(g.modules.size()));  // the wheel bodies do not exist at all
}
}  // namespace

TEST(ReferenceGroups, Chain8IsAnEightModuleChainWithoutWheels) {
  const WorldState g = load("chain8.json");
  expect_numbered_chain(g, 8);  // six modules with two neighbours, two with one (seed Fig 4.1)
  expect_stood_without_wheels(g);
}

TEST(ReferenceGroups, Chain4IsAFourModuleChainWithoutWheels) {
  const WorldState g = load("chain4.json");
  expect_numbered_chain(g, 4);
  expect_stood_without_wheels(g);
}

TEST(ReferenceGroups, GenomeLayoutsOfTheShippedChains) {
  const WorldState g8 = load("chain8.json");
  const Wiring w8 = wire_group(8, g8.docks);
  EXPECT_EQ(genome_size(w8, Encoding::network), 176u);  // seed §4.1.1
  EXPECT_EQ(genome_size(w8, Encoding::phase), 68u);     // seed §4.1.2
  EXPECT_EQ(genome_size(w8, Encoding::harmonic), 48u);
  const WorldState g4 = load("chain4.json");
  const Wiring w4 = wire_group(4, g4.docks);
  EXPECT_EQ(genome_size(w4, Encoding::network), 8u * 4 + 16u * 3);
  EXPECT_EQ(genome_size(w4, Encoding::phase), 9u * 4 - 4);
  EXPECT_EQ(genome_size(w4, Encoding::harmonic), 24u);
}

TEST(ReferenceGroups, Chain4IsTheFirstHalfOfChain8ByteForByte) {
  // the command recorded in data/groups/README.md
  const auto dir = scratch("reference_groups", "half");
  const auto out = dir / "chain4.json";
  const auto r = run_cli("group --world " + kGroups + "chain8.json --modules 0-3 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_EQ(slurp(out), slurp(kGroups + "chain4.json"));
  // and the other half is a different group (the cut is not symmetric by accident)
  const auto other = dir / "other.json";
  ASSERT_EQ(run_cli("group --world " + kGroups + "chain8.json --modules 4-7 --out " + other.string()).code, 0);
  EXPECT_NE(slurp(other), slurp(out));
}

// The whole recipe from the assembly on: about 20 CPU seconds with the fast model, too long for the default suite,
// so it runs when MODLOCO_SLOW_TESTS is set (e.g. MODLOCO_SLOW_TESTS=1 ctest -R ReferenceGroups).
TEST(ReferenceGroups, Chain8RegeneratesFromItsRecordedAssembly) {
  if (!std::getenv("MODLOCO_SLOW_TESTS")) GTEST_SKIP() << "set MODLOCO_SLOW_TESTS=1 (about 20 CPU seconds)";
  const auto dir = scratch("reference_groups", "assembly");
  // the commands recorded in data/groups/README.md: the group was cut from a run of the first fast model
  // (quickstep at 10 ms), the fast model's default until 2026-12-13
  const auto a = run_cli("assemble --modules 60 --time 500 --seed 2 --set world.model=fast --set world.fast_step=0.01 "
                         "--set world.fast_solver=quickstep --no-plot --out " +
                         (dir / "run").string());
  ASSERT_EQ(a.code, 0) << a.output;
  const auto g = run_cli("group --world " + (dir / "run" / "world.json").string() + " --path 8 --out " +
                         (dir / "chain8.json").string());
  ASSERT_EQ(g.code, 0) << g.output;
  EXPECT_EQ(slurp(dir / "chain8.json"), slurp(kGroups + "chain8.json"));
}

// the benchmark set of trees cut from the docking study (issue 18 item 4, data/groups/study/index.json)
TEST(ReferenceGroups, StudySetIsTwelveTreesOfThreeToEightModulesStoodWithoutWheels) {
  const auto index = nlohmann::json::parse(slurp(kGroups + "study/index.json"));
  ASSERT_EQ(index.size(), 12u);
  std::vector<int> sizes;
  for (const auto& e : index) {
    const WorldState g = load("study/" + e.at("name").get<std::string>() + ".json");
    const int n = static_cast<int>(g.modules.size());
    EXPECT_EQ(n, e.at("modules").get<int>());
    EXPECT_EQ(g.docks.size(), static_cast<std::size_t>(n - 1)) << e.at("name") << ": not a tree";
    expect_stood_without_wheels(g);
    sizes.push_back(n);
  }
  std::sort(sizes.begin(), sizes.end());
  EXPECT_EQ(sizes, (std::vector<int>{3, 3, 4, 4, 5, 5, 6, 6, 7, 7, 8, 8}));
}

// one group of the set regenerated from its recorded commands (a 25-module study assembly on the fast model, about
// 3 CPU seconds): the recipe of data/groups/study still gives the committed bytes
TEST(ReferenceGroups, AStudyGroupRegeneratesFromItsRecordedCommands) {
  const auto index = nlohmann::json::parse(slurp(kGroups + "study/index.json"));
  const auto& e = index.at(0);
  const auto dir = scratch("reference_groups", "study");
  const std::string name = e.at("name").get<std::string>();
  std::string assemble = e.at("commands").at(0).get<std::string>();
  std::string group = e.at("commands").at(1).get<std::string>();
  ASSERT_EQ(assemble.rfind("modloco ", 0), 0u);
  const auto at = [&](std::string& cmd, const std::string& from, const std::string& to) {
    const auto k = cmd.find(from);
    ASSERT_NE(k, std::string::npos) << cmd;
    cmd.replace(k, from.size(), to);
  };
  at(assemble, "runs/" + name, (dir / name).string() + " --no-plot");
  at(group, "runs/" + name, (dir / name).string());
  at(group, "--out data/groups/study/" + name + ".json", "--out " + (dir / "group.json").string());
  const auto a = run_cli(assemble.substr(8));
  ASSERT_EQ(a.code, 0) << a.output;
  const auto g = run_cli(group.substr(8));
  ASSERT_EQ(g.code, 0) << g.output;
  EXPECT_EQ(slurp(dir / "group.json"), slurp(kGroups + "study/" + name + ".json"));
}
