// Trajectory recording and the trajectory file: a JSON header, then zlib blocks of frame times and of
// quantised poses coded as residuals of a linear prediction (docs/viewer.md).
#include "modloco/trajectory.hpp"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>

#include "modloco/world.hpp"

namespace modloco {

using json = nlohmann::json;

namespace {

constexpr char kMagic[8] = {'M', 'L', 'T', 'R', 'A', 'J', '\r', '\n'};
constexpr int kVersion = 1;
constexpr int kPoseValues = 7;                   // x y z qw qx qy qz
constexpr std::int64_t kMaxQuantum = 1LL << 30;  // |value / unit| bound
constexpr std::size_t kMaxModules = 100000;
constexpr std::size_t kMaxHeader = 64u << 20;
constexpr double kMaxDeflateRatio = 1032;  // deflate never expands data more than this
constexpr double kMaxCoordinate = 1e7;     // m: refuse absurd header geometry

constexpr std::array<const char*, kFaces> kFaceNames = {"short_front", "short_left",   "short_right",
                                                        "short_top",   "short_bottom", "long_top",
                                                        "long_bottom", "long_rear"};

std::size_t parts_of(const TrajectoryModule& m) {
  return m.legs ? 4 : 2;
}

std::size_t body_count(const std::vector<TrajectoryModule>& mods) {
  std::size_t n = 0;
  for (const auto& m : mods) n += parts_of(m);
  return n;
}

void put_u32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

std::uint32_t get_u32(std::string_view b, std::size_t at) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i)
    v |= static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + i])) << (8 * i);
  return v;
}

std::string deflate_block(const std::string& raw) {
  uLongf n = compressBound(static_cast<uLong>(raw.size()));
  std::string out(n, '\0');
  const int rc = compress2(reinterpret_cast<Bytef*>(out.data()), &n,
                           reinterpret_cast<const Bytef*>(raw.data()), static_cast<uLong>(raw.size()), 6);
  if (rc != Z_OK)
    throw std::runtime_error("trajectory: zlib compression failed (" + std::to_string(rc) + ")");
  out.resize(n);
  return out;
}

// little-endian byte images, whatever the host order
void append_f64(std::string& out, double v) {
  std::uint64_t u;
  std::memcpy(&u, &v, 8);
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((u >> (8 * i)) & 0xff));
}
double read_f64(const unsigned char* p) {
  std::uint64_t u = 0;
  for (int i = 0; i < 8; ++i) u |= static_cast<std::uint64_t>(p[i]) << (8 * i);
  double v;
  std::memcpy(&v, &u, 8);
  return v;
}

json face_ref_json(const FaceRef& f) {
  return {{"module", f.module}, {"face", kFaceNames[static_cast<int>(f.face)]}};
}

// reading with the path of the field in every error
class Reader {
 public:
  [[noreturn]] static void fail(const std::string& path, const std::string& why) {
    throw TrajectoryError("trajectory: " + path + ": " + why);
  }
  static const json& member(const json& obj, const std::string& path, const char* key) {
    if (!obj.is_object()) fail(path, "expected an object");
    const auto it = obj.find(key);
    if (it == obj.end()) fail(join(path, key), "missing");
    return *it;
  }
  static std::string join(const std::string& path, const std::string& key) {
    return path.empty() ? key : path + "." + key;
  }
  static double number(const json& j, const std::string& path, double lo, double hi) {
    if (!j.is_number()) fail(path, std::string("expected a number, found ") + j.type_name());
    const double x = j.get<double>();
    if (!std::isfinite(x) || x < lo || x > hi)
      fail(path,
           "out of range (" + json(x).dump() + " not in [" + json(lo).dump() + ", " + json(hi).dump() + "])");
    return x;
  }
  static double number(const json& obj, const std::string& path, const char* key, double lo, double hi) {
    return number(member(obj, path, key), join(path, key), lo, hi);
  }
  static std::int64_t integer(const json& j, const std::string& path, std::int64_t lo, std::int64_t hi) {
    if (!j.is_number_integer()) fail(path, std::string("expected an integer, found ") + j.type_name());
    std::int64_t v;
    if (j.is_number_unsigned()) {
      const auto u = j.get<std::uint64_t>();
      if (u > static_cast<std::uint64_t>(hi))
        fail(path, "out of range (" + std::to_string(u) + " > " + std::to_string(hi) + ")");
      v = static_cast<std::int64_t>(u);
    } else {
      v = j.get<std::int64_t>();
    }
    if (v < lo || v > hi)
      fail(path, "out of range (" + std::to_string(v) + " not in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "])");
    return v;
  }
  static std::int64_t integer(const json& obj, const std::string& path, const char* key, std::int64_t lo,
                              std::int64_t hi) {
    return integer(member(obj, path, key), join(path, key), lo, hi);
  }
  static std::string text(const json& obj, const std::string& path, const char* key) {
    const json& j = member(obj, path, key);
    if (!j.is_string()) fail(join(path, key), std::string("expected a string, found ") + j.type_name());
    return j.get<std::string>();
  }
  static bool boolean(const json& obj, const std::string& path, const char* key) {
    const json& j = member(obj, path, key);
    if (!j.is_boolean()) fail(join(path, key), std::string("expected true or false, found ") + j.type_name());
    return j.get<bool>();
  }
  static const json& array(const json& obj, const std::string& path, const char* key) {
    const json& j = member(obj, path, key);
    if (!j.is_array()) fail(join(path, key), std::string("expected an array, found ") + j.type_name());
    return j;
  }
};

// a zlib block of the data section, inflated to exactly `expected` bytes
std::string inflate_block(std::string_view data, const json& where, const std::string& path,
                          std::uint64_t expected) {
  const auto offset = static_cast<std::uint64_t>(
      Reader::integer(where, path, "offset", 0, std::numeric_limits<std::int64_t>::max()));
  const auto bytes = static_cast<std::uint64_t>(
      Reader::integer(where, path, "bytes", 1, std::numeric_limits<std::int64_t>::max()));
  if (offset > data.size() || bytes > data.size() - offset)
    Reader::fail(path, "block [" + std::to_string(offset) + ", +" + std::to_string(bytes) +
                           ") runs past the end of the file (" + std::to_string(data.size()) +
                           " data bytes)");
  if (static_cast<double>(expected) > kMaxDeflateRatio * static_cast<double>(bytes) + 1024 ||
      expected > std::numeric_limits<uLong>::max() / 2)
    Reader::fail(path,
                 "claims " + std::to_string(expected) + " bytes from a block of " + std::to_string(bytes));
  if (bytes > std::numeric_limits<uInt>::max()) Reader::fail(path, "block larger than 4 GiB");
  z_stream zs{};
  if (inflateInit(&zs) != Z_OK) Reader::fail(path, "zlib cannot start");
  struct Ender {
    z_stream* z;
    ~Ender() { inflateEnd(z); }
  } ender{&zs};
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data() + offset));
  zs.avail_in = static_cast<uInt>(bytes);
  // grow the output as data really comes, so a stream that claims much and holds little costs little memory
  std::string out(static_cast<std::size_t>(std::min<std::uint64_t>(expected, 1u << 20)), '\0');
  for (;;) {
    if (zs.total_out == out.size() && out.size() < expected)
      out.resize(static_cast<std::size_t>(
          std::min<std::uint64_t>(expected, 2 * static_cast<std::uint64_t>(out.size()))));
    zs.next_out = reinterpret_cast<Bytef*>(out.data() + zs.total_out);
    zs.avail_out = static_cast<uInt>(std::min<std::uint64_t>(out.size() - zs.total_out, 1u << 30));
    const int rc = inflate(&zs, Z_NO_FLUSH);
    if (rc == Z_STREAM_END) break;
    if (rc == Z_OK) continue;
    if (rc == Z_BUF_ERROR && zs.avail_out == 0 && zs.total_out == expected)
      Reader::fail(path, "its zlib stream does not end after the " + std::to_string(expected) +
                             " bytes its frames need");
    if (rc == Z_BUF_ERROR && zs.avail_in == 0)
      Reader::fail(path, "truncated zlib stream (" + std::to_string(zs.total_out) + " of " +
                             std::to_string(expected) + " bytes)");
    Reader::fail(path, rc == Z_DATA_ERROR ? "corrupt zlib stream" : "zlib error " + std::to_string(rc));
  }
  if (zs.total_out != expected)
    Reader::fail(
        path, "inflates to " + std::to_string(zs.total_out) + " bytes, expected " + std::to_string(expected));
  if (zs.avail_in != 0)
    Reader::fail(path, "has " + std::to_string(zs.avail_in) + " stray bytes after its zlib stream");
  return out;
}

FaceRef read_face_ref(const json& obj, const std::string& path, const char* key, const std::set<int>& ids) {
  const json& j = Reader::member(obj, path, key);
  const std::string p = Reader::join(path, key);
  FaceRef f;
  f.module = static_cast<int>(Reader::integer(j, p, "module", 0, std::numeric_limits<int>::max()));
  if (!ids.count(f.module))
    Reader::fail(p + ".module", "module " + std::to_string(f.module) + " is not in the segment");
  const std::string name = Reader::text(j, p, "face");
  const int face = face_from_name(name);
  if (face < 0) Reader::fail(p + ".face", "unknown face '" + name + "'");
  f.face = static_cast<Face>(face);
  return f;
}

TrajectorySegment read_segment(const json& js, const std::string& path, std::string_view data,
                               const RecordSettings& st) {
  using R = Reader;
  if (!js.is_object()) R::fail(path, "expected an object");
  TrajectorySegment s;
  s.name = R::text(js, path, "name");
  const json& sh = R::member(js, path, "shape");
  const std::string sp = path + ".shape";
  s.shape.long_length = R::number(sh, sp, "long_length", 1e-6, 100);
  s.shape.short_length = R::number(sh, sp, "short_length", 1e-6, 100);
  s.shape.width = R::number(sh, sp, "width", 1e-6, 100);
  s.shape.height = R::number(sh, sp, "height", 1e-6, 100);
  s.shape.wheel_radius = R::number(sh, sp, "wheel_radius", 0, 100);
  s.shape.wheel_width = R::number(sh, sp, "wheel_width", 0, 100);
  s.arena_radius = R::number(js, path, "arena_radius", 0, kMaxCoordinate);
  s.wall_height = R::number(js, path, "wall_height", 0, kMaxCoordinate);
  s.step = R::number(js, path, "step", 1e-9, 1e3);
  if (!(s.step > 0)) R::fail(path + ".step", "must be positive");
  s.steps_per_frame = static_cast<std::uint32_t>(R::integer(js, path, "steps_per_frame", 1, 1LL << 31));

  const json& mods = R::array(js, path, "modules");
  if (mods.size() > kMaxModules)
    R::fail(path + ".modules", "more than " + std::to_string(kMaxModules) + " modules");
  std::set<int> ids;
  for (std::size_t i = 0; i < mods.size(); ++i) {
    const std::string mp = path + ".modules[" + std::to_string(i) + "]";
    TrajectoryModule m;
    m.id = static_cast<int>(R::integer(mods[i], mp, "id", 0, std::numeric_limits<int>::max()));
    m.legs = R::boolean(mods[i], mp, "legs");
    if (!ids.insert(m.id).second) R::fail(mp + ".id", "id " + std::to_string(m.id) + " appears twice");
    s.modules.push_back(m);
  }

  const auto frames = static_cast<std::uint64_t>(
      R::integer(js, path, "frames", 0, std::numeric_limits<std::uint32_t>::max()));
  const std::uint64_t values = body_count(s.modules) * kPoseValues;
  if (frames > 0 && values > std::numeric_limits<std::uint64_t>::max() / 4 / frames)
    R::fail(path + ".frames", "too many values");

  // frame times: float64, non-decreasing
  if (frames > 0) {
    const std::string raw = inflate_block(data, R::member(js, path, "times"), path + ".times", frames * 8);
    s.times.resize(frames);
    const auto* p = reinterpret_cast<const unsigned char*>(raw.data());
    for (std::uint64_t f = 0; f < frames; ++f) {
      s.times[f] = read_f64(p + 8 * f);
      if (!std::isfinite(s.times[f]))
        R::fail(path + ".times", "frame " + std::to_string(f) + " has a non-finite time");
      if (f > 0 && s.times[f] < s.times[f - 1])
        R::fail(path + ".times", "frame " + std::to_string(f) + " goes back in time");
    }
  }

  // poses: per value, per frame, the zigzag residual of a linear prediction, as four byte planes
  if (frames > 0 && values > 0) {
    const std::uint64_t n = frames * values;
    const std::string raw = inflate_block(data, R::member(js, path, "poses"), path + ".poses", n * 4);
    const auto* p = reinterpret_cast<const unsigned char*>(raw.data());
    s.poses.resize(n);
    for (std::uint64_t v = 0; v < values; ++v) {
      const double unit = v % kPoseValues < 3 ? st.pos_unit : st.quat_unit;
      std::uint32_t q1 = 0, q2 = 0;  // the two previous counts, as two's complement
      for (std::uint64_t f = 0; f < frames; ++f) {
        const std::uint64_t i = v * frames + f;
        const std::uint32_t z = static_cast<std::uint32_t>(p[i]) | static_cast<std::uint32_t>(p[n + i]) << 8 |
                                static_cast<std::uint32_t>(p[2 * n + i]) << 16 |
                                static_cast<std::uint32_t>(p[3 * n + i]) << 24;
        const std::uint32_t r = (z >> 1) ^ (0u - (z & 1u));
        const std::uint32_t q = 2u * q1 - q2 + r;
        q2 = q1;
        q1 = q;
        std::int32_t c;
        std::memcpy(&c, &q, 4);
        if (c > kMaxQuantum || c < -kMaxQuantum)
          R::fail(path + ".poses",
                  "value " + std::to_string(v) + " of frame " + std::to_string(f) + " is out of range");
        s.poses[f * values + v] = static_cast<float>(static_cast<double>(c) * unit);
      }
    }
  }

  const json& evs = R::array(js, path, "events");
  for (std::size_t i = 0; i < evs.size(); ++i) {
    const std::string ep = path + ".events[" + std::to_string(i) + "]";
    DockEvent e;
    const std::string type = R::text(evs[i], ep, "type");
    if (type != "dock" && type != "undock")
      R::fail(ep + ".type", "'" + type + "' is not \"dock\" or \"undock\"");
    e.formed = type == "dock";
    e.time = R::number(evs[i], ep, "time", -1e12, 1e12);
    e.frame =
        static_cast<std::uint32_t>(R::integer(evs[i], ep, "frame", 0, static_cast<std::int64_t>(frames)));
    e.a = read_face_ref(evs[i], ep, "a", ids);
    e.b = read_face_ref(evs[i], ep, "b", ids);
    const json& w = R::array(evs[i], ep, "where");
    if (w.size() != 3) R::fail(ep + ".where", "expected 3 numbers");
    for (int k = 0; k < 3; ++k) e.where[k] = R::number(w[k], ep + ".where", -kMaxCoordinate, kMaxCoordinate);
    s.events.push_back(e);
  }

  const json& grs = R::array(js, path, "groups");
  for (std::size_t i = 0; i < grs.size(); ++i) {
    const std::string gp = path + ".groups[" + std::to_string(i) + "]";
    GroupChange g;
    g.frame =
        static_cast<std::uint32_t>(R::integer(grs[i], gp, "frame", 0, static_cast<std::int64_t>(frames)));
    if (i == 0 && g.frame != 0) R::fail(gp + ".frame", "the first group change must be at frame 0");
    if (i > 0 && g.frame < s.groups.back().frame) R::fail(gp + ".frame", "group changes out of order");
    const json& labels = R::array(grs[i], gp, "labels");
    if (labels.size() != s.modules.size())
      R::fail(gp + ".labels",
              std::to_string(labels.size()) + " labels for " + std::to_string(s.modules.size()) + " modules");
    for (std::size_t k = 0; k < labels.size(); ++k) {
      const int l =
          static_cast<int>(R::integer(labels[k], gp + ".labels", 0, std::numeric_limits<int>::max()));
      if (!ids.count(l))
        R::fail(gp + ".labels", "label " + std::to_string(l) + " is not a module of the segment");
      g.labels.push_back(l);
    }
    s.groups.push_back(std::move(g));
  }
  if (!s.modules.empty() && frames > 0 && s.groups.empty())
    R::fail(path + ".groups", "missing the groups at frame 0");
  return s;
}

}  // namespace

ModuleShape module_shape(const ModuleParams& m) {
  return {m.long_length, m.short_length, m.width, m.height, m.wheel_radius, m.wheel_width};
}

std::size_t TrajectorySegment::bodies() const {
  return body_count(modules);
}

std::size_t TrajectorySegment::at(std::size_t f, std::size_t m, Part p) const {
  std::size_t b = 0;
  for (std::size_t i = 0; i < m; ++i) b += parts_of(modules[i]);
  return (f * bodies() + b + static_cast<std::size_t>(p)) * kPoseValues;
}

std::string encode_trajectory(const Trajectory& t) {
  const RecordSettings& st = t.settings;
  for (double u : {st.fps, st.pos_unit, st.quat_unit})
    if (!std::isfinite(u) || u <= 0)
      throw std::invalid_argument("trajectory: fps and quanta must be finite and positive");
  json header = {{"format", "modloco-trajectory"},
                 {"version", kVersion},
                 {"program", t.program},
                 {"config_hash", t.config_hash},
                 {"fps", st.fps},
                 {"pos_unit", st.pos_unit},
                 {"quat_unit", st.quat_unit},
                 {"segments", json::array()}};
  if (!t.learning.empty()) {
    json l;
    try {
      l = json::parse(t.learning);
    } catch (const json::exception& e) {
      throw std::invalid_argument(std::string("trajectory: learning is not valid JSON: ") + e.what());
    }
    if (!l.is_object()) throw std::invalid_argument("trajectory: learning must be a JSON object");
    header["learning"] = std::move(l);
  }
  std::string data;
  for (std::size_t si = 0; si < t.segments.size(); ++si) {
    const TrajectorySegment& s = t.segments[si];
    const std::string name = "trajectory: segment " + std::to_string(si) + ": ";
    const std::size_t frames = s.frames(), values = s.bodies() * kPoseValues;
    if (s.poses.size() != frames * values)
      throw std::invalid_argument(name + std::to_string(s.poses.size()) + " pose values for " +
                                  std::to_string(frames) + " frames of " + std::to_string(values));
    json seg = {{"name", s.name},
                {"shape",
                 {{"long_length", s.shape.long_length},
                  {"short_length", s.shape.short_length},
                  {"width", s.shape.width},
                  {"height", s.shape.height},
                  {"wheel_radius", s.shape.wheel_radius},
                  {"wheel_width", s.shape.wheel_width}}},
                {"arena_radius", s.arena_radius},
                {"wall_height", s.wall_height},
                {"step", s.step},
                {"steps_per_frame", s.steps_per_frame},
                {"modules", json::array()},
                {"frames", frames}};
    for (const auto& m : s.modules) seg["modules"].push_back({{"id", m.id}, {"legs", m.legs}});
    if (frames > 0) {
      std::string raw;
      raw.reserve(frames * 8);
      for (double x : s.times) {
        if (!std::isfinite(x)) throw std::invalid_argument(name + "a non-finite frame time");
        append_f64(raw, x);
      }
      const std::string z = deflate_block(raw);
      seg["times"] = {{"offset", data.size()}, {"bytes", z.size()}};
      data += z;
    }
    if (frames > 0 && values > 0) {
      const std::size_t n = frames * values;
      std::string raw(n * 4, '\0');
      auto* out = reinterpret_cast<unsigned char*>(raw.data());
      for (std::size_t v = 0; v < values; ++v) {
        const double unit = v % kPoseValues < 3 ? st.pos_unit : st.quat_unit;
        std::uint32_t q1 = 0, q2 = 0;
        for (std::size_t f = 0; f < frames; ++f) {
          const double x = s.poses[f * values + v];
          if (!std::isfinite(x)) throw std::invalid_argument(name + "a non-finite pose value");
          const double qd = std::round(x / unit);
          if (std::abs(qd) > static_cast<double>(kMaxQuantum))
            throw std::invalid_argument(name + "a pose value beyond 2^30 quanta (" + std::to_string(x) + ")");
          const auto q = static_cast<std::uint32_t>(static_cast<std::int32_t>(qd));
          // residual of the prediction 2 q[f-1] - q[f-2], modulo 2^32, zigzagged so that small means small
          const std::uint32_t r = q - (2u * q1 - q2);
          const std::uint32_t z = (r << 1) ^ (0u - (r >> 31));
          q2 = q1;
          q1 = q;
          const std::size_t i = v * frames + f;
          for (int k = 0; k < 4; ++k) out[k * n + i] = static_cast<unsigned char>((z >> (8 * k)) & 0xff);
        }
      }
      const std::string z = deflate_block(raw);
      seg["poses"] = {{"offset", data.size()}, {"bytes", z.size()}};
      data += z;
    }
    seg["events"] = json::array();
    for (const auto& e : s.events)
      seg["events"].push_back({{"type", e.formed ? "dock" : "undock"},
                               {"time", e.time},
                               {"frame", e.frame},
                               {"a", face_ref_json(e.a)},
                               {"b", face_ref_json(e.b)},
                               {"where", {e.where[0], e.where[1], e.where[2]}}});
    seg["groups"] = json::array();
    for (const auto& g : s.groups) seg["groups"].push_back({{"frame", g.frame}, {"labels", g.labels}});
    header["segments"].push_back(std::move(seg));
  }
  const std::string h = header.dump();
  std::string out(kMagic, sizeof kMagic);
  put_u32(out, static_cast<std::uint32_t>(h.size()));
  out += h;
  out += data;
  // what is written must read back: ids, labels, event frames and times are checked by the reader alone
  try {
    decode_trajectory(out);
  } catch (const TrajectoryError& e) {
    throw std::invalid_argument(std::string("trajectory: would not read back: ") + e.what());
  }
  return out;
}

Trajectory decode_trajectory(std::string_view bytes) {
  using R = Reader;
  if (bytes.size() < sizeof kMagic + 4 || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
    throw TrajectoryError("trajectory: not a modloco trajectory file (bad magic bytes)");
  const std::uint32_t hlen = get_u32(bytes, sizeof kMagic);
  const std::size_t hstart = sizeof kMagic + 4;
  if (hlen > kMaxHeader || hlen > bytes.size() - hstart)
    throw TrajectoryError("trajectory: header length " + std::to_string(hlen) +
                          " runs past the end of the file (" + std::to_string(bytes.size()) + " bytes)");
  json h;
  try {
    h = json::parse(bytes.substr(hstart, hlen));
  } catch (const json::exception& e) {
    throw TrajectoryError(std::string("trajectory: header is not valid JSON: ") + e.what());
  }
  const std::string_view data = bytes.substr(hstart + hlen);
  if (!h.is_object()) R::fail("header", "expected an object");
  if (R::text(h, "", "format") != "modloco-trajectory") R::fail("format", "not \"modloco-trajectory\"");
  const auto version = R::integer(h, "", "version", 0, std::numeric_limits<int>::max());
  if (version != kVersion)
    R::fail("version", "version " + std::to_string(version) + " is not supported (this program reads " +
                           std::to_string(kVersion) + ")");
  Trajectory t;
  t.program = R::text(h, "", "program");
  t.config_hash = R::text(h, "", "config_hash");
  t.settings.fps = R::number(h, "", "fps", 1e-6, 1e9);
  t.settings.pos_unit = R::number(h, "", "pos_unit", 1e-12, 1e3);
  t.settings.quat_unit = R::number(h, "", "quat_unit", 1e-12, 1);
  if (!(t.settings.pos_unit > 0 && t.settings.quat_unit > 0)) R::fail("pos_unit", "quanta must be positive");
  const json& segs = R::array(h, "", "segments");
  for (std::size_t i = 0; i < segs.size(); ++i) {
    t.segments.push_back(read_segment(segs[i], "segments[" + std::to_string(i) + "]", data, t.settings));
  }
  if (h.contains("learning")) {
    if (!h["learning"].is_object()) R::fail("learning", "expected an object");
    t.learning = h["learning"].dump();
  }
  return t;
}

Recorder::Recorder(RecordSettings s, std::string program, std::string config_hash) {
  for (double u : {s.fps, s.pos_unit, s.quat_unit})
    if (!std::isfinite(u) || u <= 0)
      throw std::invalid_argument("record: fps and quanta must be finite and positive, while " +
                                  std::to_string(u) + " was given");
  traj_.settings = s;
  traj_.program = std::move(program);
  traj_.config_hash = std::move(config_hash);
}

void Recorder::begin(const World& w, std::string name, std::vector<int> ids) {
  if (world_) throw std::logic_error("Recorder::begin: the previous segment was not ended");
  const int n = w.module_count();
  if (ids.empty())
    for (int i = 0; i < n; ++i) ids.push_back(i);
  if (static_cast<int>(ids.size()) != n)
    throw std::invalid_argument("Recorder::begin: " + std::to_string(ids.size()) + " ids for " +
                                std::to_string(n) + " modules");
  if (std::set<int>(ids.begin(), ids.end()).size() != ids.size() ||
      *std::min_element(ids.begin(), ids.end()) < 0)
    throw std::invalid_argument("Recorder::begin: ids must be distinct and non-negative");
  const Scenario& sc = w.scenario();
  TrajectorySegment seg;
  seg.name = std::move(name);
  seg.shape = module_shape(sc.module);
  seg.arena_radius = sc.world.arena_radius;
  seg.wall_height = sc.world.wall_height;
  seg.step = w.model().step;
  seg.steps_per_frame = static_cast<std::uint32_t>(
      std::max<long long>(1, std::llround(1 / (traj_.settings.fps * seg.step))));
  const WorldState st = w.state();
  for (int i = 0; i < n; ++i) seg.modules.push_back({ids[i], st.modules[i].legs});
  traj_.segments.push_back(std::move(seg));
  world_ = &w;
  start_steps_ = w.steps();
  seen_docks_ = w.docks();
  traj_.segments.back().groups.push_back({0, labels(w)});
  take(w);
}

void Recorder::observe(const World& w) {
  if (world_ != &w) throw std::logic_error("Recorder::observe: not the world given to begin");
  check_docks(w);
  const std::uint64_t k = traj_.segments.back().steps_per_frame;
  // due when a multiple of k steps has passed since begin; robust to calls that skip steps
  if ((w.steps() - start_steps_) / k > (last_frame_steps_ - start_steps_) / k) take(w);
}

void Recorder::end(const World& w) {
  if (world_ != &w) throw std::logic_error("Recorder::end: not the world given to begin");
  check_docks(w);
  if (w.steps() != last_frame_steps_) take(w);
  world_ = nullptr;
}

std::function<void(const World&)> Recorder::observer() {
  return [this](const World& w) { observe(w); };
}

void Recorder::take(const World& w) {
  TrajectorySegment& seg = traj_.segments.back();
  seg.times.push_back(w.time());
  for (std::size_t m = 0; m < seg.modules.size(); ++m) {
    const int parts = seg.modules[m].legs ? 4 : 2;
    for (int p = 0; p < parts; ++p) {
      const Pose pose = w.body(static_cast<int>(m), static_cast<Part>(p)).pose;
      for (double x : pose.pos) seg.poses.push_back(static_cast<float>(x));
      for (double x : pose.q) seg.poses.push_back(static_cast<float>(x));
    }
  }
  last_frame_steps_ = w.steps();
}

std::vector<int> Recorder::labels(const World& w) const {
  const TrajectorySegment& seg = traj_.segments.back();
  std::vector<int> out(seg.modules.size(), 0);
  for (const auto& g : groups(w.module_count(), w.docks())) {
    int label = std::numeric_limits<int>::max();
    for (int m : g) label = std::min(label, seg.modules[m].id);
    for (int m : g) out[m] = label;
  }
  return out;
}

void Recorder::check_docks(const World& w) {
  const std::vector<Dock>& now = w.docks();
  auto same = [](const Dock& x, const Dock& y) {
    return x.a.module == y.a.module && x.a.face == y.a.face && x.b.module == y.b.module &&
           x.b.face == y.b.face;
  };
  // docks are only ever appended today; a full comparison keeps this right should one ever be removed
  if (now.size() == seen_docks_.size() && std::equal(now.begin(), now.end(), seen_docks_.begin(), same))
    return;
  TrajectorySegment& seg = traj_.segments.back();
  auto shown = [&](FaceRef f) {
    f.module = seg.modules[f.module].id;
    return f;
  };
  auto event = [&](const Dock& d, bool formed) {
    DockEvent e;
    e.formed = formed;
    e.time = formed ? d.time : w.time();
    e.frame = static_cast<std::uint32_t>(seg.frames());
    e.a = shown(d.a);
    e.b = shown(d.b);
    Vec3 normal;
    w.face_world(d.a.module, d.a.face, e.where, normal);
    seg.events.push_back(e);
  };
  for (const Dock& d : seen_docks_)
    if (std::none_of(now.begin(), now.end(), [&](const Dock& x) { return same(x, d); })) event(d, false);
  for (const Dock& d : now)
    if (std::none_of(seen_docks_.begin(), seen_docks_.end(), [&](const Dock& x) { return same(x, d); }))
      event(d, true);
  seen_docks_ = now;
  std::vector<int> l = labels(w);
  if (l != seg.groups.back().labels) {
    const auto f = static_cast<std::uint32_t>(seg.frames());
    if (seg.groups.back().frame == f)
      seg.groups.back().labels = std::move(l);
    else
      seg.groups.push_back({f, std::move(l)});
  }
}

}  // namespace modloco
