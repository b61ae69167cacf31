// World files: round trips, continuation, and every kind of bad file refused with its field named.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "modloco/assembly.hpp"
#include "modloco/world_file.hpp"

using namespace modloco;

namespace {
Scenario small_scene() {
  Scenario s;
  s.assembly.modules = 6;
  s.world.arena_radius = 0.2;
  s.assembly.seed = 4;
  return s;
}

// a short run with at least one dock, shared by the tests below
const std::string& saved_text() {
  static const std::string text = [] {
    const Scenario s = small_scene();
    auto w = make_assembly_world(s);
    w->attach(0, Face::short_front, 1, Face::long_rear);  // a dock for sure, whatever the wandering does
    w->advance_to(2.0);
    w->canonicalise();
    return world_to_text(w->state(), "x");
  }();
  return text;
}

// replace the first `from` found after `anchor` (empty: from the start)
std::string replace_once(std::string s, const std::string& from, const std::string& to,
                         const std::string& anchor = "") {
  const auto p = s.find(from, anchor.empty() ? 0 : s.find(anchor));
  EXPECT_NE(p, std::string::npos) << from;
  if (p != std::string::npos) s.replace(p, from.size(), to);
  return s;
}

// the first line where two texts differ, for a readable failure
std::string first_difference(const std::string& a, const std::string& b) {
  std::size_t line = 1, i = 0;
  for (; i < a.size() && i < b.size() && a[i] == b[i]; ++i) line += a[i] == '\n';
  if (i == a.size() && i == b.size()) return "";
  auto excerpt = [&](const std::string& s) { return s.substr(s.rfind('\n', i) + 1, 60); };
  return "line " + std::to_string(line) + ": '" + excerpt(a) + "' vs '" + excerpt(b) + "'";
}

// Some cases below put a bad value in front of the good one and park the good one under the key "x", which keeps
// the text valid JSON. The loader refuses unknown keys before it reads the values, so the parked values are
// dropped here: what is left is the good file with exactly one value made bad.
void drop_parked(nlohmann::json& j) {
  if (j.is_object()) j.erase("x");
  if (j.is_structured())
    for (auto& v : j) drop_parked(v);
}
std::string without_parked(const std::string& text) {
  if (text.find("\"x\":") == std::string::npos) return text;
  nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded()) return text;
  drop_parked(j);
  return j.dump(1);
}

void expect_refused(const std::string& bad, const std::string& field, const std::string& words) {
  const std::string text = without_parked(bad);
  try {
    world_from_text(text, "w.json");
    ADD_FAILURE() << "accepted a bad world file (" << field << ")";
  } catch (const WorldFileError& e) {
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("w.json: ", 0), 0u) << e.what();
  }
}
}  // namespace

TEST(WorldFile, SaveLoadSaveIsIdentical) {
  const std::string& a = saved_text();
  const WorldState st = world_from_text(a, "a");
  EXPECT_EQ(first_difference(world_to_text(st, "x"), a), "");
  // through a rebuilt world as well: the physics state read back from ODE is the state that was loaded
  World w(small_scene(), st);
  EXPECT_EQ(first_difference(world_to_text(w.state(), "x"), a), "");
  EXPECT_EQ(w.docks().size(), st.docks.size());
  EXPECT_GE(st.docks.size(), 1u);
}

TEST(WorldFile, LoadedWorldContinues) {
  const Scenario s = small_scene();
  const WorldState st = world_from_text(saved_text(), "a");
  World w(s, st);
  w.advance_to(st.time + 3.0);
  EXPECT_FALSE(w.exploded()) << w.explosion();
  EXPECT_NEAR(w.time(), st.time + 3.0, 1e-9);
  EXPECT_GE(w.docks().size(), st.docks.size());
  // the dock made before saving still holds after loading
  Vec3 c1, n1, c2, n2;
  w.face_world(0, Face::short_front, c1, n1);
  w.face_world(1, Face::long_rear, c2, n2);
  EXPECT_LT(norm(c2 - c1), 0.004);
  // modules kept wandering: somebody moved
  double moved = 0;
  for (int m = 0; m < w.module_count(); ++m)
    moved = std::max(moved, norm(w.body(m, Part::long_part).pose.pos - st.modules[m].bodies[0].pose.pos));
  EXPECT_GT(moved, 0.05);
}

// Bit for bit with ODE's exact solver. With quickstep a continued run is the same experiment but not the same
// bits: quickstep keeps solver state between steps that no world file can carry (measured; docs/world-format.md).
TEST(WorldFile, ContinuingALoadedWorldMatchesTheUninterruptedRun) {
  Scenario s = small_scene();
  s.world.solver = "step";
  auto a = make_assembly_world(s);
  a->attach(0, Face::short_front, 1, Face::long_rear);  // a dock that the loader must rebuild
  a->advance_to(1.0);
  a->canonicalise();
  World b(s, world_from_text(world_to_text(a->state(), "x"), "a"));
  a->advance_to(3.0);
  b.advance_to(3.0);
  ASSERT_GE(a->docks().size(), 1u);
  EXPECT_EQ(first_difference(world_to_text(a->state(), "x"), world_to_text(b.state(), "x")), "");
}

TEST(WorldFile, BadFilesAreRefusedNamingTheField) {
  const std::string& good = saved_text();
  expect_refused("{", "", "not valid JSON");
  expect_refused("", "", "not valid JSON");
  expect_refused("[1,2]", "", "expected a JSON object");
  expect_refused(replace_once(good, "\"modloco-world\"", "\"other\""), "format", "modloco-world");
  expect_refused(replace_once(good, "\"version\": 1", "\"version\": 7"), "version", "unsupported version 7");
  expect_refused(replace_once(good, "\"version\": 1", "\"version\": \"1\""), "version", "expected an integer");
  expect_refused(replace_once(good, "\"id\": 1,", "\"id\": 0,"), "modules[1].id", "repeated id");
  expect_refused(replace_once(good, "\"time\": ", "\"time\": -5.0, \"x\": ", "\"steps\""), "time", "negative");
  expect_refused(replace_once(good, "\"time\": ", "\"time\": -5.0, \"x\": "), "docks[0].time", "negative");
  // JSON has no infinity or NaN: both are refused by the parser
  expect_refused(replace_once(good, "\"pos\": [\n", "\"pos\": [1e999,\n"), "", "not valid JSON");
  expect_refused(replace_once(good, "\"pos\": [\n", "\"pos\": [NaN,\n"), "", "not valid JSON");
  expect_refused(replace_once(good, "\"mode\": ", "\"mode\": 9, \"x\": "), "modules[0].mode", "out of range");
  expect_refused(replace_once(good, "\"quat\": [\n", "\"quat\": [\n 2.0,", "\"modules\""), "modules[0].bodies.long.quat",
                 "expected an array of 4 numbers");
  expect_refused(replace_once(good, "\"quat\": [\n", "\"quat\": [\n 2.0, 0, 0, 0],\"x\": [", "\"modules\""),
                 "modules[0].bodies.long.quat", "unit quaternion");
  expect_refused(replace_once(good, "\"pos\": [\n", "\"pos\": [\n 1e300, 0, 0],\"x\": [", "\"modules\""),
                 "modules[0].bodies.long.pos", "outside");
  expect_refused(replace_once(good, "\"legs\": true", "\"legs\": 1"), "modules[0].legs", "expected true or false");
  expect_refused(replace_once(good, "\"face\": \"short_front\"", "\"face\": \"long_left\""), "docks[0].a.face",
                 "unknown face 'long_left'");
  expect_refused(replace_once(good, "\"module\": 1", "\"module\": 99"), "docks[0].b.module", "out of range");
  expect_refused(replace_once(good, "\"module\": 1", "\"module\": 0"), "docks[0]", "cannot dock to itself");
  // a misspelt field is named as unknown; a field left out is named as missing
  expect_refused(replace_once(good, "\"wander\": {", "\"wanderer\": {"), "modules[0].wanderer", "unknown key");
  {
    nlohmann::json j = nlohmann::json::parse(good);
    j["modules"][0].erase("wander");
    expect_refused(j.dump(1), "modules[0].wander", "missing");
  }
}

TEST(WorldFile, FaceDockedTwiceIsRefused) {
  const Scenario s = small_scene();
  auto w = make_assembly_world(s);
  w->attach(0, Face::short_front, 1, Face::long_rear);
  w->attach(2, Face::short_front, 3, Face::long_rear);
  std::string text = world_to_text(w->state(), "x");
  // make the second dock claim module 0's short_front as well
  const auto second = text.find("\"module\": 2");
  ASSERT_NE(second, std::string::npos);
  text.replace(second, 11, "\"module\": 0");  // keys are sorted: this dock's a.face, short_front, came before
  expect_refused(text, "docks[1].a", "docked twice");
}

TEST(WorldFile, MissingOrDirectoryPathIsRefused) {
  EXPECT_THROW(load_world_file("/nonexistent/world.json"), WorldFileError);
  EXPECT_THROW(load_world_file("/tmp"), WorldFileError);
}

// issue 22, item 9: nlohmann keeps the last of a repeated key; the loader refuses the file and names the key
TEST(WorldFile, AKeyGivenTwiceIsRefused) {
  const std::string& good = saved_text();
  expect_refused(replace_once(good, "\"mode_time\": ", "\"mode_time\": 1.0, \"mode_time\": "), "modules[0].mode_time",
                 "given twice");
  expect_refused(replace_once(good, "\"exploded\": ", "\"exploded\": true, \"exploded\": "), "exploded", "given twice");
  expect_refused(replace_once(good, "\"face\": ", "\"face\": \"long_top\", \"face\": "), "docks[0].a.face",
                 "given twice");
}

TEST(WorldFile, ANegativeModeTimeAndAnAllZeroGeneratorAreRefused) {
  const std::string& good = saved_text();
  expect_refused(replace_once(good, "\"mode_time\": ", "\"mode_time\": -0.5, \"x\": "), "modules[0].mode_time",
                 "negative");
  nlohmann::json j = nlohmann::json::parse(good);
  j["modules"][1]["wander"]["rng"] = {0, 0, 0, 0};
  expect_refused(j.dump(1), "modules[1].wander.rng", "all zero");
  j["modules"][1]["wander"]["rng"] = {0, 0, 0, 1};  // any other state is a valid one
  EXPECT_NO_THROW(world_from_text(j.dump(1), "w.json"));
}

// issue 22, item 5: a dock whose rel disagrees with its modules' bodies was accepted (and then flung the group)
TEST(WorldFile, ADockRelInconsistentWithTheBodiesIsRefused) {
  nlohmann::json j = nlohmann::json::parse(saved_text());
  ASSERT_FALSE(j["docks"].empty());
  const nlohmann::json good_rel = j["docks"][0]["rel"];
  j["docks"][0]["rel"]["pos"][0] = good_rel["pos"][0].get<double>() + 0.9;
  expect_refused(j.dump(1), "docks[0].rel", "inconsistent with the bodies");
  j["docks"][0]["rel"]["pos"][0] = good_rel["pos"][0].get<double>() + 0.02;  // 2 cm: beyond the tolerance
  expect_refused(j.dump(1), "docks[0].rel", "mm away from where rel puts it");
  j["docks"][0]["rel"] = good_rel;
  const double a = 0.7;  // 40 degrees about z on top of the recorded turn
  const Quat extra{std::cos(a / 2), 0, 0, std::sin(a / 2)};
  const Quat q{good_rel["quat"][0].get<double>(), good_rel["quat"][1].get<double>(), good_rel["quat"][2].get<double>(),
               good_rel["quat"][3].get<double>()};
  const Quat turned = qmul(q, extra);
  j["docks"][0]["rel"]["quat"] = {turned[0], turned[1], turned[2], turned[3]};
  expect_refused(j.dump(1), "docks[0].rel", "degrees turned from where rel puts it");
  // small disagreements, as a dock's give leaves them, pass
  j["docks"][0]["rel"] = good_rel;
  j["docks"][0]["rel"]["pos"][1] = good_rel["pos"][1].get<double>() + 0.002;
  EXPECT_NO_THROW(world_from_text(j.dump(1), "w.json"));
}

// the worlds modloco ships and its fuzz seeds hold docks made by both physics models: all within the tolerance
TEST(WorldFile, ShippedWorldsPassTheDockPoseCheck) {
  const std::string src = MODLOCO_SOURCE_DIR;
  for (const char* f : {"/data/groups/chain4.json", "/data/groups/chain8.json",
                        "/data/fuzz/world/seeds/six-modules-one-dock.json", "/data/fuzz/world/seeds/chain4.json"})
    EXPECT_NO_THROW(load_world_file(src + f)) << f;
}
