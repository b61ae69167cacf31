// Sweep designs, seeds, self-checking records and the aggregate, without running any simulation.
#include "modloco/sweep.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <set>

#include "modloco/config.hpp"
#include "modloco/rng.hpp"

using namespace modloco;

namespace {

const std::string kTiny = std::string(MODLOCO_SOURCE_DIR) + "/data/sweeps/tiny.toml";

const std::string kDoc = R"([sweep]
command = "assemble"
seed = 11
repetitions = 3

[base]
assembly.modules = 5
assembly.time = 1.0
world.arena_radius = 0.15

[vary]
dock.l_max_cm = [0.2, 0.6, 1.0]
dock.delta_max_deg = [4, 20]
)";

// what a worker would return, with made-up metrics
std::string fake_output(std::mt19937& g, bool exploded = false) {
  std::uniform_int_distribution<int> comp(1, 5);
  const int c = comp(g);
  nlohmann::json r = {{"components", c},
                      {"mean_group_size", 5.0 / c},
                      {"mean_connections_per_module", std::uniform_real_distribution<double>(0, 2)(g)},
                      {"docks", 5 - c},
                      {"largest_group", 6 - c},
                      {"singletons", c - 1},
                      {"exploded", exploded}};
  return nlohmann::json{{"result", r}, {"wall_s", 0.5}}.dump();
}

}  // namespace

TEST(SweepDesign, CartesianProductWithTheLastAxisFastest) {
  const SweepDesign d = parse_sweep(kDoc, "doc.toml");
  ASSERT_EQ(d.axes.size(), 2u);
  EXPECT_EQ(d.axes[0].key, "dock.l_max_cm");
  EXPECT_EQ(d.axes[1].key, "dock.delta_max_deg");
  EXPECT_EQ(d.settings(), 6u);
  EXPECT_EQ(d.runs(), 18u);
  EXPECT_EQ(d.axes[1].values, (std::vector<std::string>{"4.0", "20.0"}));  // canonical text
  const SweepRun r = sweep_run(d, 3 * 3 + 2);  // setting 3 = (l index 1, delta index 1), repetition 2
  EXPECT_EQ(r.setting, 3u);
  EXPECT_EQ(r.repetition, 2);
  EXPECT_DOUBLE_EQ(r.scenario.dock.l_max_cm, 0.6);
  EXPECT_DOUBLE_EQ(r.scenario.dock.delta_max_deg, 20);
  EXPECT_EQ(r.scenario.assembly.modules, 5);
  EXPECT_EQ(r.scenario.assembly.seed, r.seed);
  EXPECT_EQ(d.plot.x, "dock.delta_max_deg");
  EXPECT_EQ(d.plot.curves, "dock.l_max_cm");
  EXPECT_TRUE(d.plot.figures.empty());
  EXPECT_THROW(sweep_run(d, d.runs()), std::out_of_range);
}

TEST(SweepDesign, SeedsDependOnSweepSeedAndRunIndexOnlyNotOnOrder) {
  const SweepDesign d = load_sweep(kTiny);
  std::vector<std::uint64_t> idx(d.runs());
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
  std::map<std::uint64_t, std::pair<std::uint64_t, std::string>> forward, shuffled;
  for (auto i : idx) {
    const SweepRun r = sweep_run(d, i);
    forward[i] = {r.seed, config_hash(r.scenario)};
  }
  std::mt19937 g(3);
  for (int round = 0; round < 3; ++round) {
    std::shuffle(idx.begin(), idx.end(), g);
    shuffled.clear();
    for (auto i : idx) {
      const SweepRun r = sweep_run(d, i);
      shuffled[i] = {r.seed, config_hash(r.scenario)};
    }
    EXPECT_EQ(forward, shuffled);
  }
  std::set<std::uint64_t> distinct;
  for (const auto& [i, v] : forward) {
    distinct.insert(v.first);
    EXPECT_EQ(v.first, sweep_run_seed(d.seed, i));
  }
  EXPECT_EQ(distinct.size(), d.runs());
  // the same file parsed again is the same sweep; another sweep seed gives other seeds
  EXPECT_EQ(load_sweep(kTiny).fingerprint, d.fingerprint);
  EXPECT_NE(sweep_run_seed(d.seed + 1, 0), sweep_run_seed(d.seed, 0));
}

TEST(SweepDesign, FingerprintFollowsWhatChangesResultsOnly) {
  const SweepDesign a = parse_sweep(kDoc, "a.toml");
  EXPECT_EQ(parse_sweep("# a comment\n" + kDoc, "b.toml").fingerprint, a.fingerprint);
  std::string other_seed = kDoc;
  other_seed.replace(other_seed.find("seed = 11"), 9, "seed = 12");
  EXPECT_NE(parse_sweep(other_seed, "c.toml").fingerprint, a.fingerprint);
  std::string other_base = kDoc;
  other_base.replace(other_base.find("time = 1.0"), 10, "time = 2.0");
  EXPECT_NE(parse_sweep(other_base, "d.toml").fingerprint, a.fingerprint);
  std::string other_plot = kDoc + "\n[plot]\nx = \"dock.l_max_cm\"\n";
  EXPECT_EQ(parse_sweep(other_plot, "e.toml").fingerprint, a.fingerprint);
}

TEST(SweepDesign, BadFilesNameFileLineAndKey) {
  struct Case {
    std::string doc, key;
    int line;
  };
  const std::string head = "[sweep]\ncommand = \"assemble\"\nseed = 1\nrepetitions = 2\n";
  const std::vector<Case> cases = {
      {"[sweep]\ncommand = \"assemble\"\nrepetitions = 0\n", "sweep.repetitions", 3},
      {"[sweep]\ncommand = \"fly\"\nrepetitions = 1\n", "sweep.command", 2},
      {"[sweep]\ncommand = \"optimise\"\nrepetitions = 1\n", "optimise.group", 0},
      {"[sweep]\nrepetitions = 1\n", "sweep.command", 1},
      {"[sweep]\ncommand = \"assemble\"\n", "sweep.repetitions", 1},
      {head + "colour = 3\n", "sweep.colour", 5},
      {head + "seed2 = 3\n", "sweep.seed2", 5},
      {"[sweep]\ncommand = \"assemble\"\nseed = -1\nrepetitions = 1\n", "sweep.seed", 3},
      {head + "[vary]\ndock.l_max = [0.2]\n", "dock.l_max", 6},
      {head + "[vary]\ndock.l_max_cm = 0.2\n", "dock.l_max_cm", 6},
      {head + "[vary]\ndock.l_max_cm = []\n", "dock.l_max_cm", 6},
      {head + "[vary]\ndock.l_max_cm = [0.2, 0.2]\n", "dock.l_max_cm", 6},
      {head + "[vary]\ndock.l_max_cm = [0.2, -1]\n", "dock.l_max_cm", 6},
      {head + "[vary]\ndock.l_max_cm = [0.2, \"x\"]\n", "dock.l_max_cm", 6},
      {head + "[vary]\nassembly.seed = [1, 2]\n", "assembly.seed", 6},
      {head + "[vary]\nassembly.modules = [2.5]\n", "assembly.modules", 6},
      {head + "[base]\nassembly.seed = 3\n", "assembly.seed", 6},
      {head + "[base]\nassembly.modules = [3, 4]\n", "assembly.modules", 6},
      {head + "[base]\nassembly.modules = 0\n", "assembly.modules", 6},
      {head + "[base]\ndock.l_max_cm = 0.3\n[vary]\ndock.l_max_cm = [0.2]\n", "dock.l_max_cm", 8},
      {head + "[plot]\nx = \"dock.l_max_cm\"\n", "plot.x", 6},
      {head + "[other]\na = 1\n", "other", 5},
  };
  for (const auto& c : cases) {
    try {
      parse_sweep(c.doc, "bad.toml");
      ADD_FAILURE() << "accepted:\n" << c.doc;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.file(), "bad.toml") << c.doc;
      EXPECT_EQ(e.key(), c.key) << e.what() << "\n" << c.doc;
      EXPECT_EQ(e.line(), c.line) << e.what() << "\n" << c.doc;
    }
  }
  // a TOML syntax error names its line
  try {
    parse_sweep(head + "[vary\n", "bad.toml");
    ADD_FAILURE() << "accepted a syntax error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.line(), 5) << e.what();
  }
  // a setting that breaks a cross-parameter rule is refused before anything runs, naming the setting
  try {
    parse_sweep(head + "[base]\nworld.arena_radius = 0.1\n[vary]\nassembly.modules = [2, 40]\n", "bad.toml");
    ADD_FAILURE() << "accepted 40 modules in a small arena";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.key(), "assembly.modules");
    EXPECT_NE(std::string(e.what()).find("assembly.modules = 40"), std::string::npos) << e.what();
  }
}

TEST(SweepRecord, RoundTripsAndEveryCutOrFlipIsDetected) {
  const SweepDesign d = parse_sweep(kDoc, "doc.toml");
  std::mt19937 g(5);
  const SweepRun r = sweep_run(d, 7);
  const std::string line = encode_sweep_record(d, r, fake_output(g), "test pid 1");
  EXPECT_EQ(line.find('\n'), std::string::npos);
  std::string why;
  auto rec = decode_sweep_record(d, line, &why);
  ASSERT_TRUE(rec) << why;
  EXPECT_EQ(rec->run, 7u);
  EXPECT_EQ(rec->values.size(), sweep_metric_names("assemble").size());
  for (std::size_t n = 0; n < line.size(); ++n)
    EXPECT_FALSE(decode_sweep_record(d, line.substr(0, n))) << "accepted a line cut at " << n;
  for (std::size_t pos = 0; pos < line.size(); pos += 7) {
    std::string bad = line;
    bad[pos] = bad[pos] == '1' ? '2' : '1';
    EXPECT_FALSE(decode_sweep_record(d, bad)) << "accepted a change at " << pos;
  }
  // a well-formed line of another sweep is refused
  std::string other = kDoc;
  other.replace(other.find("seed = 11"), 9, "seed = 12");
  const SweepDesign d2 = parse_sweep(other, "other.toml");
  EXPECT_FALSE(decode_sweep_record(d2, line, &why));
  EXPECT_NE(why.find("another sweep"), std::string::npos) << why;
}

TEST(SweepRecord, ANumberFieldThatIsNotAWholeNumberIsRefusedEvenWithAValidCheck) {
  const SweepDesign d = parse_sweep(kDoc, "doc.toml");
  std::mt19937 g(5);
  const std::string line = encode_sweep_record(d, sweep_run(d, 7), fake_output(g), "test pid 1");
  // the line's text with one field replaced and its check recomputed, as a damaged-but-rechecked line would be
  auto with = [&](const std::string& from, const std::string& to) {
    std::string body = line.substr(0, line.rfind(",\"check\":\""));
    const auto at = body.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    body.replace(at, from.size(), to);
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(modloco::fnv1a(body)));
    return body + ",\"check\":\"" + hex + "\"}";
  };
  std::string why;
  ASSERT_TRUE(decode_sweep_record(d, with("\"run\":7", "\"run\":7"), &why)) << why;  // the recheck itself is right
  // a float beyond uint64 (the fuzzer's input: converting it was undefined behaviour), a float, a negative number
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"\"run\":7", "\"run\":4.07596e+19"},
                                 {"\"run\":7", "\"run\":7.0"},
                                 {"\"repetition\":", "\"repetition\":-1,\"x\":"},
                                 {"\"seed\":", "\"seed\":1e300,\"x\":"}}) {
    EXPECT_FALSE(decode_sweep_record(d, with(from, to), &why)) << to;
    EXPECT_NE(why.find("not a non-negative integer"), std::string::npos) << to << ": " << why;
  }
}

TEST(SweepAggregate, SameBytesWhateverTheOrderOfRecords) {
  const SweepDesign d = parse_sweep(kDoc, "doc.toml");
  std::mt19937 g(9);
  std::vector<SweepRecord> recs;
  for (std::uint64_t i = 0; i < d.runs(); ++i) {
    const auto rec =
        decode_sweep_record(d, encode_sweep_record(d, sweep_run(d, i), fake_output(g, i == 4), "test pid 1"));
    ASSERT_TRUE(rec);
    recs.push_back(*rec);
  }
  std::vector<const SweepRecord*> ptrs;
  ptrs.reserve(recs.size());
  for (const auto& r : recs) ptrs.push_back(&r);
  const std::string csv = sweep_aggregate_csv(d, ptrs);
  for (int round = 0; round < 5; ++round) {
    std::shuffle(ptrs.begin(), ptrs.end(), g);
    EXPECT_EQ(sweep_aggregate_csv(d, ptrs), csv);
  }
  // one header and one row per setting; the exploded run is counted and left out of the means
  EXPECT_EQ(static_cast<std::size_t>(std::count(csv.begin(), csv.end(), '\n')), d.settings() + 1);
  EXPECT_EQ(csv.substr(0, csv.find('\n')).substr(0, 52),
            "setting,dock.l_max_cm,dock.delta_max_deg,runs,explod");
  const std::string row1 =
      csv.substr(csv.find("\n1,") + 1, csv.find('\n', csv.find("\n1,") + 1) - csv.find("\n1,") - 1);
  EXPECT_EQ(row1.substr(0, 14), "1,0.2,20.0,3,1") << row1;
  // a partial sweep leaves the missing settings with empty means
  ptrs.resize(2);
  const std::string part = sweep_aggregate_csv(d, ptrs);
  EXPECT_NE(part.find(",0,0,,,"), std::string::npos) << part;
}

TEST(SweepDesign, TheDockingPresetIsTheSeedsStudy) {
  const SweepDesign d = load_sweep(std::string(MODLOCO_SOURCE_DIR) + "/data/sweeps/docking-fig2.toml");
  EXPECT_EQ(d.command, "assemble");
  EXPECT_EQ(d.settings(), 60u);
  EXPECT_EQ(d.runs(), 3000u);
  EXPECT_EQ(d.base.assembly.modules, 25);
  EXPECT_DOUBLE_EQ(d.base.assembly.time, 300);
  ASSERT_EQ(d.axes.size(), 3u);
  EXPECT_EQ(d.axes[0].key, "dock.d_max_cm");
  EXPECT_EQ(d.axes[0].values, (std::vector<std::string>{"0.24", "0.5"}));
  EXPECT_EQ(d.axes[1].key, "dock.l_max_cm");
  EXPECT_EQ(d.axes[1].values, (std::vector<std::string>{"0.2", "0.4", "0.6", "0.8", "1.0"}));
  EXPECT_EQ(d.axes[2].key, "dock.delta_max_deg");
  EXPECT_EQ(d.axes[2].values, (std::vector<std::string>{"2.0", "4.0", "6.0", "8.0", "15.0", "20.0"}));
  // one figure per d_max (Figs 2.1, 2.2), delta_max along x, one curve per l_max
  EXPECT_EQ(d.plot.x, "dock.delta_max_deg");
  EXPECT_EQ(d.plot.curves, "dock.l_max_cm");
  EXPECT_EQ(d.plot.figures, (std::vector<std::string>{"dock.d_max_cm"}));
}
