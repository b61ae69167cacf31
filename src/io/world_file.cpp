// World files: every number written so that it reads back to the same bits (nlohmann's shortest
// round-trip formatting), and every field checked on the way in.
#include "modloco/world_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <set>

#include "../config/param_registry.hpp"
#include "io/json_input.hpp"
#include "modloco/files.hpp"
#include "modloco/module.hpp"
#include "modloco/version.hpp"

namespace modloco {

using json = nlohmann::json;

WorldFileError::WorldFileError(const std::string& source, std::string field, const std::string& problem)
    : std::runtime_error(source + ": " + (field.empty() ? std::string() : field + ": ") + problem),
      field_(std::move(field)) {}

namespace {

constexpr double kMaxPosition = 1e4;  // m: far beyond any arena
constexpr double kMaxSpeed = 1e6;     // m/s and rad/s: far beyond the explosion thresholds
// how far a docked pair's bodies may be from their dock's rel (docs/world-format.md says how these were chosen)
constexpr double kDockShiftTolerance = 0.01;         // m
constexpr double kDockTurnTolerance = kPi / 180 * 30;  // rad

constexpr std::array<const char*, kParts> kPartNames = {"long", "short", "wheel_left", "wheel_right"};

json vec(const Vec3& v) { return json::array({v[0], v[1], v[2]}); }
json quat(const Quat& q) { return json::array({q[0], q[1], q[2], q[3]}); }

json body_json(const BodyState& b) {
  return {{"pos", vec(b.pose.pos)}, {"quat", quat(b.pose.q)}, {"linvel", vec(b.linvel)}, {"angvel", vec(b.angvel)}};
}

// reading with a field path in every error
class Reader {
 public:
  explicit Reader(std::string source) : src_(std::move(source)) {}
  [[noreturn]] void fail(const std::string& field, const std::string& why) const { throw WorldFileError(src_, field, why); }

  // an object whose keys are all among `keys`: a misspelt or invented field is refused, not ignored
  void only(const json& obj, const std::string& path, std::initializer_list<const char*> keys) const {
    if (!obj.is_object()) fail(path, "expected an object");
    for (auto it = obj.begin(); it != obj.end(); ++it)
      if (std::none_of(keys.begin(), keys.end(), [&](const char* k) { return it.key() == k; }))
        fail(path.empty() ? it.key() : path + "." + it.key(), "unknown key (docs/world-format.md lists the fields)");
  }
  const json& member(const json& obj, const std::string& path, const char* key) const {
    if (!obj.is_object()) fail(path, "expected an object");
    auto it = obj.find(key);
    if (it == obj.end()) fail(path.empty() ? key : path + "." + key, "missing");
    return *it;
  }
  double number(const json& j, const std::string& path) const {
    if (!j.is_number()) fail(path, std::string("expected a number, found ") + j.type_name());
    const double x = j.get<double>();
    if (!std::isfinite(x)) fail(path, "not finite");
    return x;
  }
  double number(const json& obj, const std::string& path, const char* key) const {
    return number(member(obj, path, key), path + "." + key);
  }
  std::int64_t integer(const json& obj, const std::string& path, const char* key, std::int64_t lo,
                       std::int64_t hi) const {
    const json& j = member(obj, path, key);
    const std::string f = path.empty() ? key : path + "." + key;
    if (!j.is_number_integer()) fail(f, std::string("expected an integer, found ") + j.type_name());
    const std::int64_t v = j.is_number_unsigned() && j.get<std::uint64_t>() > static_cast<std::uint64_t>(INT64_MAX)
                               ? INT64_MAX
                               : j.get<std::int64_t>();
    if (v < lo || v > hi) fail(f, "value " + std::to_string(v) + " out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return v;
  }
  std::uint64_t unsigned_int(const json& j, const std::string& f) const {
    if (!j.is_number_unsigned() && !(j.is_number_integer() && j.get<std::int64_t>() >= 0))
      fail(f, "expected a non-negative integer");
    return j.get<std::uint64_t>();
  }
  bool boolean(const json& obj, const std::string& path, const char* key) const {
    const json& j = member(obj, path, key);
    if (!j.is_boolean()) fail(path + "." + key, std::string("expected true or false, found ") + j.type_name());
    return j.get<bool>();
  }
  template <std::size_t N>
  std::array<double, N> array(const json& obj, const std::string& path, const char* key) const {
    const json& j = member(obj, path, key);
    const std::string f = path + "." + key;
    if (!j.is_array() || j.size() != N) fail(f, "expected an array of " + std::to_string(N) + " numbers");
    std::array<double, N> a{};
    for (std::size_t i = 0; i < N; ++i) a[i] = number(j[i], f + "[" + std::to_string(i) + "]");
    return a;
  }
  Quat unit_quat(const json& obj, const std::string& path, const char* key) const {
    const Quat q = array<4>(obj, path, key);
    const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (std::abs(n - 1) > 1e-6) fail(path + "." + key, "not a unit quaternion (norm " + std::to_string(n) + ")");
    return q;
  }
  // finite but absurd values (a body a light-year away) are refused as well: ODE would accept and then fail
  Vec3 bounded(const json& obj, const std::string& path, const char* key, double bound, const char* unit) const {
    const Vec3 v = array<3>(obj, path, key);
    for (double x : v)
      if (std::abs(x) > bound)
        fail(path + "." + key, "component outside ±" + detail::format_double(bound) + " " + unit);
    return v;
  }
  BodyState body(const json& obj, const std::string& path) const {
    only(obj, path, {"pos", "quat", "linvel", "angvel"});
    BodyState b;
    b.pose.pos = bounded(obj, path, "pos", kMaxPosition, "m");
    b.pose.q = unit_quat(obj, path, "quat");
    b.linvel = bounded(obj, path, "linvel", kMaxSpeed, "m/s");
    b.angvel = bounded(obj, path, "angvel", kMaxSpeed, "rad/s");
    return b;
  }
  Face face(const json& obj, const std::string& path) const {
    const json& j = member(obj, path, "face");
    if (!j.is_string()) fail(path + ".face", "expected a face name");
    const int f = face_from_name(j.get<std::string>());
    if (f < 0) fail(path + ".face", "unknown face '" + j.get<std::string>() + "'");
    return static_cast<Face>(f);
  }

 private:
  std::string src_;
};

// A dock's `rel` is where b's docked part sat relative to a's when the dock formed; the dock holds it there up
// to its stops and its give, so the bodies of a world modloco saved are never far from it. A rel far from them
// would make the loader pull b across to it and the solver fling the group apart.
void check_dock_pose(const Reader& r, const WorldState& st, const Dock& d, const std::string& p) {
  // which part a face is on does not depend on the module's dimensions
  const int pa = static_cast<int>(face_geometry(ModuleParams{}, d.a.face).part);
  const int pb = static_cast<int>(face_geometry(ModuleParams{}, d.b.face).part);
  const Pose now = relative(st.modules[d.a.module].bodies[pa].pose, st.modules[d.b.module].bodies[pb].pose);
  const double shift = norm(now.pos - d.rel.pos);
  const Quat turn = qmul(qconj(d.rel.q), now.q);
  const double angle = 2 * std::acos(std::min(1.0, std::abs(turn[0])));
  auto off = [&](const char* what, double value, double unit, const char* unit_name, double limit) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%.4g %s %s where rel puts it (tolerance %.4g %s, docs/world-format.md)",
                  value / unit, unit_name, what, limit / unit, unit_name);
    r.fail(p + ".rel", std::string("inconsistent with the bodies: b's docked part is ") + buf);
  };
  if (!(shift <= kDockShiftTolerance)) off("away from", shift, 1e-3, "mm", kDockShiftTolerance);
  if (!(angle <= kDockTurnTolerance)) off("turned from", angle, kPi / 180, "degrees", kDockTurnTolerance);
}

}  // namespace

std::string world_to_text(const WorldState& st, const std::string& hash) {
  json mods = json::array();
  for (const ModuleState& m : st.modules) {
    json bodies = json::object();
    for (int i = 0; i < (m.legs ? kParts : 2); ++i) bodies[kPartNames[i]] = body_json(m.bodies[i]);
    json rng = json::array();
    for (std::uint64_t w : m.wander.rng) rng.push_back(w);
    mods.push_back({{"id", m.id},
                    {"legs", m.legs},
                    {"mode", static_cast<int>(m.mode)},
                    {"mode_time", m.mode_time},
                    {"passive", m.passive},
                    {"target", {m.target[0], m.target[1]}},
                    {"wheel_speed", {m.wheel_speed[0], m.wheel_speed[1]}},
                    {"joint_angle", {m.joint_angle[0], m.joint_angle[1]}},
                    {"bodies", bodies},
                    {"wander",
                     {{"rng", rng},
                      {"left", m.wander.left},
                      {"right", m.wander.right},
                      {"clock", m.wander.clock},
                      {"periods", m.wander.periods}}}});
  }
  json docks = json::array();
  for (const Dock& d : st.docks)
    docks.push_back({{"a", {{"module", d.a.module}, {"face", face_name(d.a.face)}}},
                     {"b", {{"module", d.b.module}, {"face", face_name(d.b.face)}}},
                     {"time", d.time},
                     {"rel", {{"pos", vec(d.rel.pos)}, {"quat", quat(d.rel.q)}}}});
  json doc = {{"format", "modloco-world"},
              {"version", kWorldFormatVersion},
              {"modloco_version", version()},
              {"config_hash", hash},
              {"time", st.time},
              {"steps", st.steps},
              {"ode_seed", st.ode_seed},
              {"exploded", st.exploded},
              {"explosion", st.explosion},
              {"modules", mods},
              {"docks", docks}};
  return doc.dump(1) + "\n";
}

WorldState world_from_text(std::string_view text, const std::string& source) {
  const Reader r(source);
  json doc;
  try {
    doc = detail::parse_json_unique_keys(text);
  } catch (const json::exception& e) {
    r.fail("", std::string("not valid JSON: ") + e.what());
  } catch (const detail::DuplicateJsonKey& e) {
    r.fail(e.field(), "given twice (a field appears once)");
  }
  if (!doc.is_object()) r.fail("", "expected a JSON object");
  r.only(doc, "", {"format", "version", "modloco_version", "config_hash", "time", "steps", "ode_seed", "exploded",
                   "explosion", "modules", "docks"});
  const json& fmt = r.member(doc, "", "format");
  if (!fmt.is_string() || fmt.get<std::string>() != "modloco-world") r.fail("format", "expected \"modloco-world\"");
  const auto ver = r.integer(doc, "", "version", 0, INT32_MAX);
  if (ver != kWorldFormatVersion)
    r.fail("version", "unsupported version " + std::to_string(ver) + " (this modloco reads version " +
                          std::to_string(kWorldFormatVersion) + ")");
  WorldState st;
  st.time = r.number(doc, "", "time");
  if (st.time < 0) r.fail("time", "negative");
  st.steps = r.unsigned_int(r.member(doc, "", "steps"), "steps");
  st.ode_seed = r.unsigned_int(r.member(doc, "", "ode_seed"), "ode_seed");
  st.exploded = r.boolean(doc, "", "exploded");
  if (auto it = doc.find("explosion"); it != doc.end()) {
    if (!it->is_string()) r.fail("explosion", std::string("expected a string, found ") + it->type_name());
    st.explosion = it->get<std::string>();
  }
  const json& mods = r.member(doc, "", "modules");
  if (!mods.is_array()) r.fail("modules", "expected an array");
  if (mods.size() > 100000) r.fail("modules", "more than 100000 modules");
  for (std::size_t i = 0; i < mods.size(); ++i) {
    const std::string p = "modules[" + std::to_string(i) + "]";
    const json& mj = mods[i];
    r.only(mj, p, {"id", "legs", "mode", "mode_time", "passive", "target", "wheel_speed", "joint_angle", "bodies",
                   "wander"});
    ModuleState m;
    m.id = static_cast<int>(r.integer(mj, p, "id", 0, INT32_MAX));
    if (m.id != static_cast<int>(i))
      r.fail(p + ".id", "expected " + std::to_string(i) + ", found " + std::to_string(m.id) +
                            " (ids are 0..n-1 in order; a repeated id is refused)");
    m.legs = r.boolean(mj, p, "legs");
    m.mode = static_cast<Mode>(r.integer(mj, p, "mode", 0, 2));
    m.mode_time = r.number(mj, p, "mode_time");
    if (m.mode_time < 0) r.fail(p + ".mode_time", "negative");
    m.passive = r.boolean(mj, p, "passive");
    m.target = r.array<2>(mj, p, "target");
    m.wheel_speed = r.array<2>(mj, p, "wheel_speed");
    m.joint_angle = r.array<2>(mj, p, "joint_angle");
    const json& bodies = r.member(mj, p, "bodies");
    r.only(bodies, p + ".bodies", {"long", "short", "wheel_left", "wheel_right"});
    for (int b = 0; b < (m.legs ? kParts : 2); ++b)
      m.bodies[b] = r.body(r.member(bodies, p + ".bodies", kPartNames[b]), p + ".bodies." + kPartNames[b]);
    if (!m.legs && (bodies.contains("wheel_left") || bodies.contains("wheel_right")))
      r.fail(p + ".bodies", "wheel bodies given for a module without legs");
    const json& w = r.member(mj, p, "wander");
    r.only(w, p + ".wander", {"rng", "left", "right", "clock", "periods"});
    const json& rng = r.member(w, p + ".wander", "rng");
    if (!rng.is_array() || rng.size() != 4) r.fail(p + ".wander.rng", "expected 4 integers");
    for (int k = 0; k < 4; ++k) m.wander.rng[k] = r.unsigned_int(rng[k], p + ".wander.rng[" + std::to_string(k) + "]");
    if (m.wander.rng == Rng::State{})
      r.fail(p + ".wander.rng", "all zero: xoshiro256** never leaves that state (it would draw 0 forever)");
    m.wander.left = r.number(w, p + ".wander", "left");
    m.wander.right = r.number(w, p + ".wander", "right");
    m.wander.clock = r.number(w, p + ".wander", "clock");
    m.wander.periods = static_cast<int>(r.integer(w, p + ".wander", "periods", 0, INT32_MAX));
    st.modules.push_back(m);
  }
  const json& docks = r.member(doc, "", "docks");
  if (!docks.is_array()) r.fail("docks", "expected an array");
  std::set<std::pair<int, int>> used;
  for (std::size_t i = 0; i < docks.size(); ++i) {
    const std::string p = "docks[" + std::to_string(i) + "]";
    r.only(docks[i], p, {"a", "b", "time", "rel"});
    Dock d;
    for (int side = 0; side < 2; ++side) {
      const std::string sp = p + (side ? ".b" : ".a");
      const json& e = r.member(docks[i], p, side ? "b" : "a");
      r.only(e, sp, {"module", "face"});
      FaceRef f;
      f.module = static_cast<int>(r.integer(e, sp, "module", 0, static_cast<std::int64_t>(st.modules.size()) - 1));
      f.face = r.face(e, sp);
      if (!used.insert({f.module, static_cast<int>(f.face)}).second)
        r.fail(sp, "face " + std::string(face_name(f.face)) + " of module " + std::to_string(f.module) +
                       " is docked twice");
      (side ? d.b : d.a) = f;
    }
    if (d.a.module == d.b.module) r.fail(p, "a module cannot dock to itself");
    if (d.a.module > d.b.module) r.fail(p, "a.module must be the lower id");
    d.time = r.number(docks[i], p, "time");
    if (d.time < 0) r.fail(p + ".time", "negative");
    if (d.time > st.time) r.fail(p + ".time", "later than the world's time");
    const json& rel = r.member(docks[i], p, "rel");
    r.only(rel, p + ".rel", {"pos", "quat"});
    d.rel.pos = r.bounded(rel, p + ".rel", "pos", 1.0, "m (docked parts are centimetres apart)");
    d.rel.q = r.unit_quat(rel, p + ".rel", "quat");
    check_dock_pose(r, st, d, p);
    st.docks.push_back(d);
  }
  return st;
}

WorldState load_world_file(const std::filesystem::path& path) {
  std::string text;
  try {
    text = read_file(path);
  } catch (const std::exception& e) {
    // read_file names the path already
    std::string why = e.what();
    const std::string prefix = path.string() + ": ";
    if (why.rfind(prefix, 0) == 0) why = why.substr(prefix.size());
    throw WorldFileError(path.string(), "", why);
  }
  return world_from_text(text, path.string());
}

std::string world_config_hash(std::string_view text) {
  const json doc = json::parse(text, nullptr, false);
  if (doc.is_object() && doc.contains("config_hash") && doc["config_hash"].is_string())
    return doc["config_hash"].get<std::string>();
  return "";
}

}  // namespace modloco
