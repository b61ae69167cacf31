// The layers of docs/architecture.md, checked on the sources: ODE is included only under src/engine/ode, the
// engine seam names no docking, mode, wandering or oscillator code, and the public headers name no ODE type.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// the #include lines of every .cpp and .hpp below `dir`
std::vector<std::pair<fs::path, std::string>> includes(const fs::path& dir) {
  std::vector<std::pair<fs::path, std::string>> out;
  const std::regex inc(R"(^\s*#\s*include\s*[<"]([^>"]+)[>"])");
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file() || (e.path().extension() != ".cpp" && e.path().extension() != ".hpp")) continue;
    std::istringstream lines(read(e.path()));
    for (std::string line; std::getline(lines, line);)
      if (std::smatch m; std::regex_search(line, m, inc)) out.emplace_back(e.path(), m[1]);
  }
  return out;
}

const fs::path kRoot = MODLOCO_SOURCE_DIR;

TEST(Layering, OdeIsIncludedOnlyInTheOdeBackend) {
  int ode = 0;
  for (const auto& [file, header] : includes(kRoot / "src"))
    if (header.rfind("ode/", 0) == 0) {
      ++ode;
      EXPECT_NE(fs::relative(file, kRoot).string().rfind("src/engine/ode/", 0), std::string::npos) << file;
    }
  EXPECT_GT(ode, 0);
  for (const auto& [file, header] : includes(kRoot / "include")) EXPECT_NE(header.rfind("ode/", 0), 0u) << file;
}

// MuJoCo likewise, only under src/engine/mujoco (docs/mujoco.md); the public headers name none of its types
TEST(Layering, MujocoIsIncludedOnlyInTheMujocoBackend) {
  for (const auto& [file, header] : includes(kRoot / "src"))
    if (header.rfind("mujoco/", 0) == 0)
      EXPECT_EQ(fs::relative(file, kRoot).string().rfind("src/engine/mujoco/", 0), 0u) << file;
  for (const auto& [file, header] : includes(kRoot / "include")) EXPECT_NE(header.rfind("mujoco/", 0), 0u) << file;
}

TEST(Layering, TheEngineKnowsNoDockingControlOrOscillators) {
  for (const auto& [file, header] : includes(kRoot / "src/engine"))
    for (const char* above : {"docking", "dock_modes", "wander", "controller", "cpg", "locomotion", "assembly"})
      EXPECT_EQ(header.find(above), std::string::npos) << file << " includes " << header;
}

TEST(Layering, DockingAndControlSeeNoOde) {
  for (const char* dir : {"src/docking", "src/control", "src/world", "src/locomotion", "src/model"})
    for (const auto& [file, header] : includes(kRoot / dir)) {
      EXPECT_NE(header.rfind("ode/", 0), 0u) << file;
      EXPECT_EQ(header.find("engine/ode"), std::string::npos) << file;
    }
}

// docking (the contact hook and its tests) sits below the World and the experiments: it names none of them, nor
// the controllers, oscillators or optimisers
TEST(Layering, DockingKnowsNothingAboveIt) {
  int seen = 0;
  for (const auto& [file, header] : includes(kRoot / "src/docking")) {
    ++seen;
    for (const char* above : {"world", "experiments", "assembly", "dock_modes", "wander", "controller", "cpg",
                              "locomotion", "learn", "optim", "sweep", "parallel"})
      EXPECT_EQ(header.find(above), std::string::npos) << file << " includes " << header;
  }
  EXPECT_GT(seen, 0);
}

// the folders a newcomer looks for (README, Layout) exist, and the old names are gone
TEST(Layering, TheLayoutNamesTheArchitecture) {
  for (const char* dir : {"src/model", "src/engine/ode", "src/engine/mujoco", "src/control", "src/docking", "src/cpg",
                          "src/locomotion", "src/learn", "src/optim", "src/parallel", "src/experiments", "src/io",
                          "src/config", "src/world"})
    EXPECT_TRUE(fs::is_directory(kRoot / dir)) << dir;
  EXPECT_TRUE(fs::is_regular_file(kRoot / "include/modloco/state.hpp"));
  for (const char* old : {"src/assembly", "src/experiment", "src/physics"})
    EXPECT_FALSE(fs::exists(kRoot / old)) << old;
}

}  // namespace
