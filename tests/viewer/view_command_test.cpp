// modloco view: the page it writes embeds the trajectory and the bundled viewer, and bad input is refused.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "modloco/files.hpp"

namespace {

namespace fs = std::filesystem;

int cli(const std::string& args) {
  const std::string cmd = std::string(MODLOCO_CLI) + " " + args + " > /dev/null 2>&1";
  return WEXITSTATUS(std::system(cmd.c_str()));
}

struct ViewTest : ::testing::Test {
  fs::path dir = fs::temp_directory_path() / ("modloco_view_" + std::to_string(::getpid()));
  void SetUp() override { fs::remove_all(dir); }
  void TearDown() override { fs::remove_all(dir); }
};

}  // namespace

TEST_F(ViewTest, WritesOneSelfContainedPage) {
  ASSERT_EQ(cli("assemble --modules 3 --time 0.5 --no-plot --record --out " + dir.string()), 0);
  const int rc = cli("view " + dir.string());
  if (rc == 1) GTEST_SKIP() << "viewer not built (no npm at configure time)";
  ASSERT_EQ(rc, 0);
  const std::string page = modloco::read_file(dir / "replay.html");
  EXPECT_EQ(page.rfind("<!doctype html>", 0), 0u);
  EXPECT_EQ(page.find("@MODLOCO_"), std::string::npos);  // both placeholders filled
  // the data: base64 of the file, which starts with the magic "MLTRAJ\r\n"
  EXPECT_NE(page.find("<script id=\"trajectory\" type=\"application/octet-stream\">TUxUUkFKDQ"),
            std::string::npos);
  EXPECT_NE(page.find("WebGLRenderer"), std::string::npos);  // three.js itself is inside
  EXPECT_EQ(page.find("<script src"), std::string::npos);
  // --out writes elsewhere
  ASSERT_EQ(cli("view " + dir.string() + " --out " + (dir / "other.html").string()), 0);
  EXPECT_EQ(modloco::read_file(dir / "other.html"), page);
}

TEST_F(ViewTest, RefusesMissingAndDamagedTrajectories) {
  fs::create_directories(dir);
  std::ofstream(dir / "trajectory.mlt")
      << std::string("MLTRAJ\r\n\x05\0\0\0{\"a\":", 17);  // header cut short
  const int rc = cli("view " + dir.string());
  if (rc == 1) GTEST_SKIP() << "viewer not built";
  EXPECT_EQ(rc, 2);
  EXPECT_FALSE(fs::exists(dir / "replay.html"));
  fs::remove(dir / "trajectory.mlt");
  EXPECT_EQ(cli("view " + dir.string()), 2);
  EXPECT_EQ(cli("view " + (dir / "nowhere").string()), 2);
}

namespace {

// exit code and stderr of the command line run with `env` before it
std::pair<int, std::string> cli_err(const std::string& env, const std::string& args, const fs::path& err) {
  const std::string cmd = env + " " + std::string(MODLOCO_CLI) + " " + args + " > /dev/null 2> " + err.string();
  const int rc = WEXITSTATUS(std::system(cmd.c_str()));
  return {rc, modloco::read_file(err)};
}

}  // namespace

TEST_F(ViewTest, VideoOptionsAreCheckedBeforeAnythingIsWritten) {
  ASSERT_EQ(cli("assemble --modules 3 --time 0.5 --no-plot --record --out " + dir.string()), 0);
  const fs::path err = dir / "err.txt";
  const std::string v = "view " + dir.string() + " --video " + (dir / "v.mp4").string();
  const std::pair<std::string, std::string> bad[] = {
      {"view " + dir.string() + " --video " + (dir / "v.avi").string(), "--video"},
      {v + " --video-size 100x7", "--video-size"},
      {v + " --video-size 1280x", "--video-size"},
      {v + " --video-fps 0", "--video-fps"},
      {v + " --video-speed -1", "--video-speed"},
      {v + " --video-from 3", "--video-from"},  // the run is 0.5 s long
      {v + " --video-from 0.3 --video-to 0.2", "--video-to"},
  };
  for (const auto& [args, option] : bad) {
    SCOPED_TRACE(args);
    const auto [rc, text] = cli_err("", args, err);
    if (rc == 1 && text.find("not built") != std::string::npos) GTEST_SKIP() << "viewer not built";
    EXPECT_EQ(rc, 2);
    EXPECT_NE(text.find(option), std::string::npos) << text;
    EXPECT_FALSE(fs::exists(dir / "replay.html"));
    EXPECT_FALSE(fs::exists(dir / "v.mp4"));
    EXPECT_FALSE(fs::exists(dir / "v.avi"));
  }
}

// without chromium or ffmpeg on PATH the export says which is missing and how to get it, and writes nothing
TEST_F(ViewTest, VideoNamesTheMissingTools) {
  ASSERT_EQ(cli("assemble --modules 3 --time 0.5 --no-plot --record --out " + dir.string()), 0);
  const fs::path err = dir / "err.txt";
  const auto [rc, text] = cli_err("env PATH=" + (dir / "nothing").string(),
                                  "view " + dir.string() + " --video " + (dir / "v.gif").string(), err);
  if (rc == 1 && text.find("not built") != std::string::npos) GTEST_SKIP() << "viewer not built";
  EXPECT_EQ(rc, 1);
  EXPECT_NE(text.find("not found on PATH: chromium and ffmpeg"), std::string::npos) << text;
  EXPECT_NE(text.find("apt-get install chromium ffmpeg"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(dir / "replay.html"));
  EXPECT_FALSE(fs::exists(dir / "v.gif"));
}
