// Injected faults: absurd motor torque, the largest and a too-large time step, absurd gravity, bodies started
// inside each other, NaN and infinite parameters, a gait at full amplitude driven by absurd motors. Every run
// must end in one of two ways: rejected at the boundary (exit code 2, one message), or run and, if the physics
// blew up, flagged `exploded` (exit code 1, and the files say so, with the reason). None may crash (a signal,
// an abort). A sweep holding such settings and an optimisation meeting such gaits carry on and record them.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/cli_run.hpp"
#include "modloco/world.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const std::string kGroup = std::string(MODLOCO_SOURCE_DIR) + "/data/groups/chain4.json";
const std::string kAbsurdMotors = " --set module.kp=10000 --set module.motor_fmax=10000";
const std::string kShortGait =
    " --set locomotion.settle=0.5 --set locomotion.transition=0.5 --set locomotion.eval_time=2"
    " --set locomotion.pretest_cycles=3";

fs::path scratch(const std::string& name) { return modloco::test::scratch("modloco_faults", name); }

modloco::test::CliSplitResult run(const std::string& args, const fs::path& dir) {
  return modloco::test::run_cli_split(args, dir.parent_path() / (dir.filename().string() + ".io"));
}

json read_json(const fs::path& p) { return json::parse(modloco::test::slurp(p)); }

// an assembly run that must have been flagged: exit code 1, and world.json and metrics.json say why
void expect_flagged_exploded(const modloco::test::CliSplitResult& r, const fs::path& out) {
  EXPECT_EQ(r.code, 1) << r.err << r.out;
  EXPECT_NE(r.out.find("[EXPLODED]"), std::string::npos) << r.out;
  ASSERT_TRUE(fs::exists(out / "metrics.json")) << "an exploded run must still write its files";
  const json m = read_json(out / "metrics.json"), w = read_json(out / "world.json");
  EXPECT_TRUE(m.at("exploded").get<bool>());
  EXPECT_TRUE(w.at("exploded").get<bool>());
  EXPECT_NE(w.at("explosion").get<std::string>().find("above world.explode_"), std::string::npos)
      << w.at("explosion");
}

// a run that was not flagged must really be sane: every body finite and below the explosion thresholds
void expect_sane_or_flagged(const modloco::test::CliSplitResult& r, const fs::path& out) {
  ASSERT_TRUE(r.code == 0 || r.code == 1) << "exit " << r.code << ": " << r.err;
  const json w = read_json(out / "world.json");
  if (r.code == 1) {
    expect_flagged_exploded(r, out);
    return;
  }
  EXPECT_FALSE(w.at("exploded").get<bool>());
  for (const auto& m : w.at("modules"))
    for (const auto& [part, b] : m.at("bodies").items()) {
      double v2 = 0, w2 = 0;
      for (int i = 0; i < 3; ++i) {
        v2 += b.at("linvel")[i].get<double>() * b.at("linvel")[i].get<double>();
        w2 += b.at("angvel")[i].get<double>() * b.at("angvel")[i].get<double>();
      }
      EXPECT_LE(v2, 20.0 * 20.0) << "module " << m.at("id") << " " << part;
      EXPECT_LE(w2, 2000.0 * 2000.0) << "module " << m.at("id") << " " << part;
    }
}

void expect_refused(const modloco::test::CliSplitResult& r, const std::string& words, const fs::path& out) {
  EXPECT_EQ(r.code, 2) << r.err << r.out;
  EXPECT_NE(r.err.find(words), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "more than one line: " << r.err;
  EXPECT_FALSE(fs::exists(out)) << "a refused run made its folder";
}

}  // namespace

TEST(InjectedFaults, AbsurdMotorTorqueOnADockedGroupIsFlaggedExploded) {
  const fs::path out = scratch("torque");
  const auto r = run("assemble --load " + kGroup + " --time 1 --no-plot" + kAbsurdMotors + " --out " + out.string(), out);
  expect_flagged_exploded(r, out);
  // the same at the largest time step the parameter table allows
  const fs::path out2 = scratch("torque_step");
  const auto r2 = run("assemble --load " + kGroup + " --time 1 --no-plot --set world.step=0.05" + kAbsurdMotors +
                          " --out " + out2.string(), out2);
  expect_flagged_exploded(r2, out2);
}

TEST(InjectedFaults, AbsurdGravityAtTheLargestStepIsFlaggedAndAHugeStepIsRefused) {
  const std::string base = "assemble --modules 6 --time 1 --seed 1 --no-plot --set world.arena_radius=0.2";
  const fs::path out = scratch("gravity");
  expect_flagged_exploded(run(base + " --set world.gravity=1000 --set world.step=0.05 --out " + out.string(), out), out);
  for (const std::string step : {"1", "0.06", "1e300"}) {
    const fs::path o = scratch("step");
    expect_refused(run(base + " --set world.step=" + step + " --out " + o.string(), o), "world.step", o);
  }
  // the fast model takes its own step: the same bounds
  const fs::path o = scratch("fast_step");
  expect_refused(run(base + " --set world.model=fast --set world.fast_step=0.5 --out " + o.string(), o),
                 "world.fast_step", o);
}

TEST(InjectedFaults, NanAndInfiniteParametersAreRefusedAtTheBoundary) {
  const std::string base = "assemble --modules 6 --time 1 --no-plot";
  for (const std::string kv : {"world.step=nan", "module.kp=inf", "module.motor_fmax=-inf", "dock.fmax=NaN",
                               "world.gravity=1e309", "locomotion.frequency=nan"}) {
    const fs::path o = scratch("nan");
    expect_refused(run(base + " --set " + kv + " --out " + o.string(), o), kv.substr(0, kv.find('=')), o);
  }
  // in a scenario file (TOML has nan and inf literals), and in an optimisation's and a sweep's input
  const fs::path dir = scratch("nanfiles");
  modloco::test::write_text(dir / "nan.toml", "[module]\nkp = nan\n");
  modloco::test::write_text(dir / "inf.toml", "[sweep]\ncommand = \"assemble\"\nrepetitions = 1\n[vary]\nmodule.motor_fmax = [5.0, inf]\n");
  const fs::path o = dir / "out";
  expect_refused(run(base + " --config " + (dir / "nan.toml").string() + " --out " + o.string(), o), "module.kp", o);
  expect_refused(run("optimise --group " + kGroup + " --config " + (dir / "nan.toml").string() + " --out " + o.string(), o),
                 "module.kp", o);
  expect_refused(run("sweep --config " + (dir / "inf.toml").string() + " --out " + o.string(), o), "module.motor_fmax", o);
  fs::remove_all(dir);
}

// a real world of 6 modules made with `model`, then every module moved onto module 0 (2 mm apart), docks dropped
fs::path overlapping_world(const std::string& model) {
  const fs::path made = scratch("overlap_src_" + model);
  EXPECT_EQ(run("assemble --modules 6 --time 0.5 --seed 1 --no-plot --set world.arena_radius=0.2 --set world.model=" +
                    model + " --out " + made.string(), made).code, 0);
  json w = read_json(made / "world.json");
  w["docks"] = json::array();
  for (std::size_t i = 1; i < w["modules"].size(); ++i) {
    w["modules"][i]["bodies"] = w["modules"][0]["bodies"];
    for (auto& [part, b] : w["modules"][i]["bodies"].items())
      b["pos"][1] = b["pos"][1].get<double>() + 0.002 * static_cast<double>(i);
  }
  modloco::test::write_text(made / "overlap.json", w.dump(1));
  return made / "overlap.json";
}

TEST(InjectedFaults, BodiesStartedInsideEachOtherAreRefusedAtLoad) {
  for (const std::string model : {"reference", "fast"}) {
    // the settings that made the file, so that the refusal is the only line on stderr (no "made with config" note)
    const std::string made = " --modules 6 --time 0.5 --seed 1 --no-plot --set world.arena_radius=0.2 --set world.model=" + model;
    const fs::path file = overlapping_world(model);
    // a collision pass before the first step, whatever the solver: refused before any physics runs
    const fs::path o = scratch("overlap_refused");
    expect_refused(run("assemble --load " + file.string() + made + " --out " + o.string(), o), "starts inside module", o);
  }
  // the resting contacts of a real group are shallower than the default bound, deeper than a tiny one: the
  // groups of optimise and evaluate pass through the same check
  const fs::path o = scratch("overlap_group");
  expect_refused(run("optimise --group " + kGroup + " --algo random --budget 1s --set world.max_start_depth=1e-5 --out " +
                         o.string(), o),
                 "world.max_start_depth", o);
}

// issue 22 item 8: a world of modules stacked in one place went through the whole collision pass (every pair
// overlaps) before it was refused: 10 000 modules took 54 s of CPU. A first pass over balls inside the boxes, in
// a grid, stops at the first pair too deep; the message names that pair (module order) as a lower bound.
TEST(InjectedFaults, ModulesStackedInOnePlaceAreRefusedByTheFirstPairFound) {
  modloco::Scenario s;
  modloco::World w(s);
  for (int i = 0; i < 500; ++i) w.add_module(1e-5 * i, 0, 0, true);
  EXPECT_EQ(modloco::start_overlap_problem(w),
            "module 1 (long part) starts inside module 0 (long part): overlap at least 20 mm, more than "
            "world.max_start_depth (2 mm)");
  // boxes that touch without their balls overlapping deeply are left to the exact collision pass: side by side
  // 15 mm apart the balls (radius 10 mm) overlap by 5 mm, the boxes (20 mm wide) by 5 mm as well
  modloco::World two(s);
  two.add_module(0, 0, 0, true);
  two.add_module(0, 0.015, 0, true);
  const std::string why = modloco::start_overlap_problem(two);
  EXPECT_NE(why.find("module 1 (long part) starts inside module 0 (long part): overlap at least 5 mm"),
            std::string::npos) << why;
  modloco::World apart(s);
  apart.add_module(0, 0, 0, true);
  apart.add_module(0, 0.021, 0, true);
  EXPECT_EQ(modloco::start_overlap_problem(apart), "");
}

// issue 22 item 3: a joint target past the limit in a world file used to drive the joint into its stop, past it
// (1.6-1.85 rad on quickstep) and spin the module at 24-48 rad/s unflagged; the API clamps, the loader refuses
TEST(InjectedFaults, JointTargetsBeyondTheLimitAreRefusedAtLoad) {
  const std::string made = " --modules 3 --time 0.2 --seed 1 --no-plot --set world.arena_radius=0.2";
  const fs::path src = scratch("target_src");
  ASSERT_EQ(run("assemble" + made + " --out " + src.string(), src).code, 0);
  json w = read_json(src / "world.json");
  w["modules"][1]["target"][0] = 2.5;
  modloco::test::write_text(src / "far.json", w.dump(1));
  const fs::path o = scratch("target_refused");
  expect_refused(run("assemble --load " + (src / "far.json").string() + made + " --out " + o.string(), o),
                 "module 1's joint target on axis 0 is 2.5 rad", o);
  // inside +-pi/2, but past a smaller module.joint_limit
  w["modules"][1]["target"][0] = 0;
  w["modules"][2]["target"][1] = -1.2;
  modloco::test::write_text(src / "past.json", w.dump(1));
  expect_refused(run("assemble --load " + (src / "past.json").string() + made +
                         " --set module.joint_limit=1 --out " + o.string(), o),
                 "module.joint_limit = 1 rad", o);
  // the limit itself, and the little past it that a saved world holds, still load
  w["modules"][2]["target"][1] = -(1.5707963267948966 + 3e-4);
  modloco::test::write_text(src / "edge.json", w.dump(1));
  EXPECT_EQ(run("assemble --load " + (src / "edge.json").string() + made + " --out " + o.string(), o).code, 0);
}

TEST(InjectedFaults, BodiesStartedInsideEachOtherWithTheCheckOffAreResolvedOrFlagged) {
  const std::string off = " --set world.max_start_depth=1";
  const fs::path file = overlapping_world("reference");
  // the exact solver pushes them apart faster than world.explode_speed: flagged
  const fs::path hard = scratch("overlap_step");
  expect_flagged_exploded(run("assemble --load " + file.string() + off + " --time 1 --no-plot --set world.solver=step --out " +
                                  hard.string(), hard), hard);
  // quickstep with stiff contacts: flagged too
  const fs::path stiff = scratch("overlap_stiff");
  expect_flagged_exploded(run("assemble --load " + file.string() + off +
                                  " --time 1 --no-plot --set world.erp=1 --set world.contact_erp=1 --out " + stiff.string(),
                              stiff), stiff);
  // quickstep with the default soft contacts, both models: either way, never a crash or a silent blow-up
  for (const std::string model : {"reference", "fast"}) {
    const fs::path soft = scratch("overlap_" + model);
    expect_sane_or_flagged(run("assemble --load " + overlapping_world(model).string() + off +
                                   " --time 1 --no-plot --set world.model=" + model + " --out " + soft.string(), soft),
                           soft);
  }
}

TEST(InjectedFaults, AFullAmplitudeGaitOnAbsurdMotorsIsRejectedAsExploded) {
  const fs::path dir = scratch("gait");
  // every gene at the top of its range: the largest amplitudes and the extreme reference angles
  json best = {{"genes", std::vector<double>(24, 1.0)}, {"meta", {{"group", kGroup}, {"encoding", "harmonic"}}}};
  modloco::test::write_text(dir / "best.json", best.dump());
  const auto r = run("evaluate --params " + (dir / "best.json").string() + kShortGait + kAbsurdMotors +
                         " --set locomotion.frequency=100", dir);
  EXPECT_EQ(r.code, 1) << r.err << r.out;
  EXPECT_NE(r.out.find("REJECTED: exploded: module"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("fitness 0.000000"), std::string::npos) << r.out;
  // the same gait on the shipped motors: scored or rejected by a named check, never a crash
  const auto ok = run("evaluate --params " + (dir / "best.json").string() + kShortGait, dir);
  EXPECT_TRUE(ok.code == 0 || ok.code == 1) << ok.code << ": " << ok.err;
  EXPECT_NE(ok.out.find(ok.code == 0 ? "accepted" : "REJECTED: "), std::string::npos) << ok.out;
  fs::remove_all(dir);
}

TEST(InjectedFaults, ASweepWithExplodingSettingsRecordsEveryRunAndCountsTheExplosions) {
  const fs::path dir = scratch("sweep");
  modloco::test::write_text(dir / "faults.toml",
                            "[sweep]\ncommand = \"assemble\"\nseed = 3\nrepetitions = 2\n[base]\nassembly.modules = 4\n"
                            "assembly.time = 0.5\nworld.arena_radius = 0.2\nworld.step = 0.05\n"
                            "[vary]\nworld.gravity = [9.81, 1000.0]\n");
  const fs::path out = dir / "out";
  const auto r = run("sweep --config " + (dir / "faults.toml").string() + " --out " + out.string() + " --jobs 2 --no-plot", out);
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("4 of 4 runs recorded"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("2 flagged exploded"), std::string::npos) << r.out;
  int exploded = 0, lines = 0;
  std::istringstream runs(modloco::test::slurp(out / "runs.jsonl"));
  for (std::string l; std::getline(runs, l); ++lines) {
    const json j = json::parse(l);
    const bool e = j.at("result").at("exploded").get<bool>();
    exploded += e;
    EXPECT_EQ(e, j.at("params").at("world.gravity").get<double>() > 100) << l;
  }
  EXPECT_EQ(lines, 4);
  EXPECT_EQ(exploded, 2);
  // the aggregate keeps the count and leaves the exploded runs out of the means
  const std::string agg = modloco::test::slurp(out / "aggregate.csv");
  EXPECT_NE(agg.find("\n1,1000.0,2,2,,"), std::string::npos) << agg;
  fs::remove_all(dir);
}

TEST(InjectedFaults, AnOptimisationWhoseGaitsExplodeCarriesOnAndSaysSo) {
  const fs::path out = scratch("optimise");
  const auto r = run("optimise --group " + kGroup + " --algo random --option batch=2 --budget 12s --seed 1 --jobs 2" +
                         kShortGait + kAbsurdMotors + " --out " + out.string(), out);
  ASSERT_EQ(r.code, 0) << r.err << r.out;
  const json best = read_json(out / "best.json");
  EXPECT_EQ(best.at("status"), "complete");
  EXPECT_GE(best.at("evaluations").get<int>(), 3);
  EXPECT_EQ(best.at("fitness").get<double>(), 0.0);
  EXPECT_NE(best.at("info").get<std::string>().find("exploded"), std::string::npos) << best.dump();
  std::istringstream log(modloco::test::slurp(out / "log.csv"));
  int rows = 0;
  for (std::string l; std::getline(log, l);) ++rows;
  EXPECT_GE(rows, 3) << "a header and a row per step";
}
