// Trajectories: recording leaves a run's bits alone, frames and docking events land where they should, the
// file round-trips, and every kind of damaged file is refused with a TrajectoryError.
#include "modloco/trajectory.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "modloco/assembly.hpp"
#include "modloco/files.hpp"

using namespace modloco;

namespace {

Scenario small_scene() {
  Scenario s;
  s.assembly.modules = 6;
  s.world.arena_radius = 0.2;
  s.assembly.seed = 4;
  return s;
}

// every number of a world state as raw bits, so that two runs compare exactly
std::vector<std::uint64_t> state_bits(const World& w) {
  std::vector<std::uint64_t> out;
  auto put = [&](double x) {
    std::uint64_t u;
    std::memcpy(&u, &x, 8);
    out.push_back(u);
  };
  const WorldState st = w.state();
  put(st.time);
  out.push_back(st.steps);
  out.push_back(st.ode_seed);
  for (const auto& m : st.modules) {
    put(m.mode_time);
    out.push_back(static_cast<std::uint64_t>(m.mode));
    for (const auto& b : m.bodies) {
      for (double x : b.pose.pos) put(x);
      for (double x : b.pose.q) put(x);
      for (double x : b.linvel) put(x);
      for (double x : b.angvel) put(x);
    }
    for (double x : m.wheel_speed) put(x);
  }
  for (const auto& d : st.docks) {
    out.push_back(static_cast<std::uint64_t>(d.a.module * 8 + static_cast<int>(d.a.face)));
    out.push_back(static_cast<std::uint64_t>(d.b.module * 8 + static_cast<int>(d.b.face)));
    put(d.time);
  }
  return out;
}

// a short recording with one dock formed while recording, made by hand so that it is there for sure
struct HandRun {
  std::unique_ptr<World> world;
  Trajectory traj;
};
HandRun hand_run() {
  Scenario s = small_scene();
  s.assembly.modules = 3;
  HandRun r;
  r.world = make_assembly_world(s);
  Recorder rec({}, "test", "abc");
  rec.begin(*r.world, "assembly", {10, 11, 12});
  for (int i = 0; i < 40; ++i) {
    r.world->step();
    rec.observe(*r.world);
  }
  r.world->attach(0, Face::short_front, 2, Face::long_rear);
  for (int i = 0; i < 30; ++i) {
    r.world->step();
    rec.observe(*r.world);
  }
  rec.end(*r.world);
  r.traj = rec.trajectory();
  return r;
}

// the bytes of a file with its header replaced by `edit(header)`; the data section kept
std::string with_header(const std::string& file, const std::function<void(nlohmann::json&)>& edit) {
  std::uint32_t n = 0;
  for (int i = 0; i < 4; ++i)
    n |= static_cast<std::uint32_t>(static_cast<unsigned char>(file[8 + i])) << (8 * i);
  nlohmann::json h = nlohmann::json::parse(file.substr(12, n));
  edit(h);
  const std::string text = h.dump();
  std::string out = file.substr(0, 8);
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((text.size() >> (8 * i)) & 0xff));
  return out + text + file.substr(12 + n);
}

void expect_refused(const std::string& bytes, const std::string& words) {
  try {
    decode_trajectory(bytes);
    ADD_FAILURE() << "accepted a bad file (" << words << ")";
  } catch (const TrajectoryError& e) {
    EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(Trajectory, RecordingLeavesTheRunUnchanged) {
  const Scenario s = small_scene();
  auto plain = make_assembly_world(s);
  const AssemblyRun a = run_assembly(*plain, 3.0);
  auto recorded = make_assembly_world(s);
  Recorder rec;
  rec.begin(*recorded, "assembly");
  const AssemblyRun b = run_assembly(*recorded, 3.0, {}, rec.observer());
  rec.end(*recorded);
  EXPECT_EQ(state_bits(*plain), state_bits(*recorded));
  EXPECT_EQ(a.series.size(), b.series.size());
  EXPECT_EQ(plain->docks().size(), recorded->docks().size());
  // and the recorder did record: a frame every 33 steps from 0 to 2970, then the last at 3000
  EXPECT_EQ(rec.trajectory().segments.at(0).frames(), 92u);
}

TEST(Trajectory, FramesEventsAndGroups) {
  const HandRun r = hand_run();
  ASSERT_EQ(r.traj.segments.size(), 1u);
  const TrajectorySegment& seg = r.traj.segments[0];
  EXPECT_EQ(seg.steps_per_frame, 33u);  // round(1 / (30 fps x 1 ms))
  ASSERT_EQ(seg.frames(), 4u);          // steps 0, 33, 66 and the end at 70
  EXPECT_DOUBLE_EQ(seg.times[0], 0.0);
  EXPECT_NEAR(seg.times[1], 0.033, 1e-12);
  EXPECT_NEAR(seg.times[3], 0.070, 1e-12);
  ASSERT_EQ(seg.modules.size(), 3u);
  EXPECT_EQ(seg.modules[1].id, 11);
  EXPECT_TRUE(seg.modules[1].legs);
  EXPECT_EQ(seg.bodies(), 12u);
  EXPECT_EQ(seg.poses.size(), 4u * 12 * 7);
  // the last frame holds the world's poses as they are now
  const Pose p = r.world->body(2, Part::wheel_right).pose;
  const std::size_t i = seg.at(3, 2, Part::wheel_right);
  for (int k = 0; k < 3; ++k) EXPECT_FLOAT_EQ(seg.poses[i + k], static_cast<float>(p.pos[k]));
  for (int k = 0; k < 4; ++k) EXPECT_FLOAT_EQ(seg.poses[i + 3 + k], static_cast<float>(p.q[k]));
  // one dock, seen after step 40: shown ids, first frame after it, where face a is
  ASSERT_EQ(seg.events.size(), 1u);
  const DockEvent& e = seg.events[0];
  EXPECT_TRUE(e.formed);
  EXPECT_EQ(e.a.module, 10);
  EXPECT_EQ(e.a.face, Face::short_front);
  EXPECT_EQ(e.b.module, 12);
  EXPECT_EQ(e.frame, 2u);
  EXPECT_NEAR(e.time, 0.040, 1e-12);
  EXPECT_GT(std::hypot(e.where[0], e.where[1]), 0.0);
  ASSERT_EQ(seg.groups.size(), 2u);
  EXPECT_EQ(seg.groups[0].frame, 0u);
  EXPECT_EQ(seg.groups[0].labels, (std::vector<int>{10, 11, 12}));
  EXPECT_EQ(seg.groups[1].frame, 2u);
  EXPECT_EQ(seg.groups[1].labels, (std::vector<int>{10, 11, 10}));
}

TEST(Trajectory, SegmentsFollowOneAnother) {
  Scenario s = small_scene();
  s.assembly.modules = 2;
  s.assembly.legs = false;
  auto w1 = make_assembly_world(s);
  auto w2 = make_assembly_world(small_scene());
  Recorder rec(RecordSettings{.fps = 100});
  rec.begin(*w1, "first", {4, 7});
  EXPECT_THROW(rec.begin(*w2, "second"), std::logic_error);
  EXPECT_THROW(rec.observe(*w2), std::logic_error);
  rec.end(*w1);  // nothing moved: no second frame
  rec.begin(*w2, "second");
  for (int i = 0; i < 25; ++i) {
    w2->step();
    rec.observe(*w2);
  }
  rec.end(*w2);
  const Trajectory& t = rec.trajectory();
  ASSERT_EQ(t.segments.size(), 2u);
  EXPECT_EQ(t.segments[0].frames(), 1u);
  EXPECT_EQ(t.segments[0].bodies(), 4u);  // no wheels
  EXPECT_EQ(t.segments[1].steps_per_frame, 10u);
  EXPECT_EQ(t.segments[1].frames(), 4u);  // 0, 10, 20, 25
  EXPECT_EQ(t.segments[1].modules.size(), 6u);
  const Trajectory back = decode_trajectory(encode_trajectory(t));
  ASSERT_EQ(back.segments.size(), 2u);
  EXPECT_EQ(back.segments[0].name, "first");
  EXPECT_EQ(back.segments[0].modules[1].id, 7);
  EXPECT_FALSE(back.segments[0].modules[1].legs);
  EXPECT_DOUBLE_EQ(back.settings.fps, 100);
}

TEST(Trajectory, RecorderRejectsBadSettings) {
  EXPECT_THROW(Recorder(RecordSettings{.fps = 0}), std::invalid_argument);
  EXPECT_THROW(Recorder(RecordSettings{.fps = std::nan("")}), std::invalid_argument);
  EXPECT_THROW(Recorder(RecordSettings{.pos_unit = -1}), std::invalid_argument);
  auto w = make_assembly_world(small_scene());
  Recorder rec;
  EXPECT_THROW(rec.begin(*w, "x", {0, 1}), std::invalid_argument);              // 2 ids for 6 modules
  EXPECT_THROW(rec.begin(*w, "x", {0, 1, 2, 3, 4, 4}), std::invalid_argument);  // repeated
}

TEST(Trajectory, RoundTripWithinAQuantum) {
  const HandRun r = hand_run();
  const std::string bytes = encode_trajectory(r.traj);
  const Trajectory back = decode_trajectory(bytes);
  EXPECT_EQ(back.program, "test");
  EXPECT_EQ(back.config_hash, "abc");
  const TrajectorySegment &a = r.traj.segments[0], &b = back.segments[0];
  EXPECT_EQ(b.times, a.times);
  ASSERT_EQ(b.poses.size(), a.poses.size());
  for (std::size_t i = 0; i < a.poses.size(); ++i) {
    const double unit = i % 7 < 3 ? r.traj.settings.pos_unit : r.traj.settings.quat_unit;
    ASSERT_NEAR(b.poses[i], a.poses[i], unit * 0.51) << i;
  }
  EXPECT_EQ(b.events.size(), 1u);
  EXPECT_EQ(b.events[0].b.face, Face::long_rear);
  EXPECT_EQ(b.events[0].where, a.events[0].where);
  EXPECT_EQ(b.groups[1].labels, a.groups[1].labels);
  EXPECT_DOUBLE_EQ(b.shape.wheel_radius, a.shape.wheel_radius);
  EXPECT_DOUBLE_EQ(b.arena_radius, 0.2);
  // quantised values store again to the very same bytes
  EXPECT_EQ(encode_trajectory(back), bytes);
}

TEST(Trajectory, EncoderRefusesWhatItCannotStore) {
  Trajectory t = hand_run().traj;
  t.segments[0].poses.pop_back();
  EXPECT_THROW(encode_trajectory(t), std::invalid_argument);
  t = hand_run().traj;
  t.segments[0].poses[5] = std::numeric_limits<float>::infinity();
  EXPECT_THROW(encode_trajectory(t), std::invalid_argument);
  t.segments[0].poses[5] = 1e5f;  // 100 km at 10 um
  EXPECT_THROW(encode_trajectory(t), std::invalid_argument);
  t = hand_run().traj;
  t.segments[0].groups[1].labels.pop_back();  // the reader would refuse it, so the writer does
  EXPECT_THROW(encode_trajectory(t), std::invalid_argument);
  t = hand_run().traj;
  t.segments[0].modules[2].id = 10;
  EXPECT_THROW(encode_trajectory(t), std::invalid_argument);
}

TEST(Trajectory, RefusesDamagedFiles) {
  const std::string good = encode_trajectory(hand_run().traj);
  expect_refused("", "bad magic");
  expect_refused("MLTRAJ\r\nxxxx" + std::string(10, 'x'), "header length");
  expect_refused(with_header(good, [](auto& h) { h["version"] = 2; }), "version 2 is not supported");
  expect_refused(with_header(good, [](auto& h) { h.erase("fps"); }), "fps: missing");
  expect_refused(with_header(good, [](auto& h) { h["pos_unit"] = -1; }), "pos_unit: out of range");
  expect_refused(with_header(good, [](auto& h) { h["segments"][0]["frames"] = 5; }),
                 "segments[0].times: inflates to 32 bytes, expected 40");
  expect_refused(with_header(good,
                             [](auto& h) {
                               h["segments"][0]["poses"]["bytes"] =
                                   h["segments"][0]["poses"]["bytes"].template get<int>() - 9;
                             }),
                 "segments[0].poses: truncated zlib stream");
  expect_refused(with_header(good, [](auto& h) { h["segments"][0]["frames"] = 3; }), "does not end");
  expect_refused(with_header(good, [](auto& h) { h["segments"][0]["frames"] = -3; }), "frames: out of range");
  expect_refused(with_header(good, [](auto& h) { h["segments"][0]["frames"] = 4000000000; }), "claims");
  expect_refused(with_header(good, [](auto& h) { h["segments"][0]["poses"]["offset"] = 1 << 30; }),
                 "runs past the end");
  expect_refused(with_header(good, [](auto& h) { h["segments"][0]["modules"][1]["id"] = 10; }),
                 "appears twice");
  expect_refused(with_header(good, [](auto& h) { h["segments"][0]["modules"][1]["legs"] = 1; }),
                 "expected true or false");
  expect_refused(with_header(good, [](auto& h) { h["segments"][0]["events"][0]["a"]["module"] = 3; }),
                 "not in the segment");
  expect_refused(with_header(good, [](auto& h) { h["segments"][0]["events"][0]["b"]["face"] = "top"; }),
                 "unknown face 'top'");
  expect_refused(with_header(good, [](auto& h) { h["segments"][0]["events"][0]["frame"] = 9; }),
                 "events[0].frame: out of range");
  expect_refused(with_header(good, [](auto& h) { h["segments"][0]["groups"][1]["labels"].erase(0); }),
                 "2 labels for 3 modules");
  expect_refused(with_header(good, [](auto& h) { h["segments"][0]["groups"][0]["frame"] = 1; }),
                 "at frame 0");
  expect_refused(with_header(good, [](auto& h) { h["segments"][0]["step"] = "fast"; }),
                 "expected a number, found string");
  expect_refused(good.substr(0, good.size() - 5), "");
}

TEST(Trajectory, NeverAcceptsGarbageSilently) {
  // every truncation and a byte flipped at many places: a TrajectoryError or a valid trajectory, nothing else
  const std::string good = encode_trajectory(hand_run().traj);
  int refused = 0;
  for (std::size_t n = 0; n < good.size(); n += 7) {
    try {
      decode_trajectory(good.substr(0, n));
    } catch (const TrajectoryError&) {
      ++refused;
    }
  }
  EXPECT_EQ(refused, static_cast<int>((good.size() + 6) / 7));  // no prefix is a whole file
  for (std::size_t at = 0; at < good.size(); at += 3) {
    std::string bad = good;
    bad[at] = static_cast<char>(bad[at] ^ 0x5a);
    try {
      decode_trajectory(bad);
    } catch (const TrajectoryError&) {
    }
  }
}

TEST(Trajectory, AssembleRecordWritesAFile) {
  const auto dir = std::filesystem::temp_directory_path() / ("modloco_rec_" + std::to_string(::getpid()));
  const std::string cmd = std::string(MODLOCO_CLI) +
                          " assemble --modules 4 --time 1 --seed 2 --no-plot --record --out " + dir.string() +
                          " > /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const Trajectory t = decode_trajectory(read_file(dir / "trajectory.mlt"));
  ASSERT_EQ(t.segments.size(), 1u);
  EXPECT_EQ(t.segments[0].modules.size(), 4u);
  EXPECT_EQ(t.segments[0].frames(), 32u);  // steps 0, 33, ..., 990 and the end at 1000
  EXPECT_DOUBLE_EQ(t.segments[0].times.back(), 1.0);
  EXPECT_EQ(t.program.rfind("modloco ", 0), 0u);
  EXPECT_EQ(t.config_hash.size(), 16u);
  const std::string bad =
      std::string(MODLOCO_CLI) + " assemble --time 1 --record-fps 0 --out " + dir.string() + " 2> /dev/null";
  EXPECT_EQ(WEXITSTATUS(std::system(bad.c_str())), 2);
  std::filesystem::remove_all(dir);
}
