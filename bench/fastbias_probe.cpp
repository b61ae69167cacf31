// Why the fast model docked more than the reference (docs/performance.md, "Why the fast model docked more"):
// runs one assembly and prints one JSON line of what separates the models besides the end metrics.
//
//   modloco_fastbias_probe --model reference|fast [--setting S1] [--seed 1] [--modules 25] [--time 60]
//                          [--set key=value ...]
//   modloco_fastbias_probe --model M --encounters N [--first K] [--group K]   (paired encounters, below)
//   modloco_fastbias_probe --model M --still N [--yaw DEG] [--time T]         (a docked chain at rest, below)
//   modloco_fastbias_probe --model M --turn 1 [--time T]                      (one module turning, below)
//   modloco_fastbias_probe --model M --windows W --alt name:model[:key=value...] ... [--seed N] [--time T]
//                                                                        (paired windows of one run, below)
//
// Touch episodes: a pair of modules whose boxes touch (World::touching()), the episode ending when the pair
// has not touched for `kGap` of simulated time, so a contact that flickers on and off counts once in either
// model. Each episode is classed by the pair at its start (both free wanderers, one in a group, both in
// different groups, both in one group) and counted as docked when the pair docked during it. Speeds are taken
// from positions one second apart (so they do not depend on the step), per module class over the whole
// second: free (wander mode, no dock), docked and untouched (in a group none of whose members touched
// anything that second).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <string>
#include <vector>

#include "modloco/assembly.hpp"
#include "modloco/config.hpp"
#include "modloco/rng.hpp"
#include "validation_settings.hpp"

using namespace modloco;
using json = nlohmann::json;

namespace {

constexpr double kGap = 0.1;  // s without contact that ends a touch episode
json g_sets = json::array();  // the run's --set list, recorded in every line it prints

[[noreturn]] void usage() {
  std::fprintf(stderr,
               "usage: modloco_fastbias_probe --model reference|fast [--setting S1|S2|S3] [--seed N] "
               "[--modules N] [--time T] [--set key=value ...]\n"
               "       modloco_fastbias_probe --model M --encounters N [--first K] [--group K] [--setting S] "
               "[--set ...]\n"
               "       modloco_fastbias_probe --model M --still N [--yaw DEG] [--time T] [--set ...]\n"
               "       modloco_fastbias_probe --model M --turn 1 [--time T] [--set ...]\n"
               "       modloco_fastbias_probe --model M --windows W --alt name:model[:key=value...] ... "
               "[--seed N] [--time T] [--setting S] [--set ...]\n");
  std::exit(2);
}

// group id of every module (the smallest module id in its component)
std::vector<int> group_ids(int n, const std::vector<Dock>& docks) {
  std::vector<int> parent(static_cast<std::size_t>(n));
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const Dock& d : docks) {
    const int a = find(d.a.module), b = find(d.b.module);
    parent[std::max(a, b)] = std::min(a, b);
  }
  for (int i = 0; i < n; ++i) parent[i] = find(i);
  return parent;
}

double heading(const BodyState& b) {
  const Vec3 x = rotate(b.pose.q, {1, 0, 0});
  return std::atan2(x[1], x[0]);
}

struct Episode {
  double start = 0, last = 0;
  std::string kind;
  bool docked = false;
  double r = 0;            // distance of the pair's midpoint from the arena centre at the start (m)
  double heading = 0;      // angle between the two modules' headings at the start (rad, 0 .. pi)
  double dock_after = -1;  // time from the start to the dock (s); -1 when none
};

// mean and count of a running sum
struct Mean {
  double sum = 0, sum2 = 0;
  long n = 0;
  void add(double x) {
    sum += x;
    sum2 += x * x;
    ++n;
  }
  json out() const { return {{"n", n}, {"mean", n ? sum / n : 0.0}, {"rms", n ? std::sqrt(sum2 / n) : 0.0}}; }
};

// Paired encounters: two free wanderers set on a course to meet (B 5-10 cm from A, heading at A within
// +-60 degrees), both wandering on their own streams, for up to 4 s or until their touch ends; the same
// encounter index gives the same start in either model. With `group` K > 0, B heads a docked, stopped chain
// of K + 1 modules instead (each long rear held by the next one's short front, behind B) and only A's touches
// count. One JSON line per encounter: touched, docked, touch duration (s), time of the first touch (s). At 5
// cm apart the two modules can touch from the start: about a quarter of the touching encounters do (first
// touch within 20 ms); analyses should set those apart (docs/performance.md, "The whole-run excess").
int encounters(const Scenario& s, long first, long count, bool trace, int group) {
  constexpr double kMaxTime = 4;
  const std::clock_t c0 = std::clock();
  for (long e = first; e < first + count; ++e) {
    Rng rng(derive_seed(s.assembly.seed, static_cast<std::uint64_t>(e), "encounter"));
    const double yaw_a = 2 * kPi * rng.uniform();
    const double dist = 0.05 + 0.05 * rng.uniform(), bearing = 2 * kPi * rng.uniform();
    const double bx = dist * std::cos(bearing), by = dist * std::sin(bearing);
    const double yaw_b = std::atan2(-by, -bx) + (rng.uniform() - 0.5) * 2 * kPi / 3;
    World w(s);
    w.add_module(0, 0, yaw_a, true, Mode::wander, derive_seed(s.assembly.seed, 2 * e, "encounter wander"));
    w.add_module(bx, by, yaw_b, true, Mode::wander,
                 derive_seed(s.assembly.seed, 2 * e + 1, "encounter wander"));
    const auto docks_at_start = static_cast<std::size_t>(group);
    for (int k = 1; k <= group; ++k) {
      // B heads a docked, stopped chain instead: each module's long rear held by the next one's short front,
      // behind B (away from A), so that B's free front faces A. (Until 2026-12-13 the second module was
      // docked to B's short front, between B and A, where it could overlap A at the start:
      // docs/performance.md, "The whole-run excess".)
      w.add_module(bx - 0.2 * k * std::cos(yaw_b), by - 0.2 * k * std::sin(yaw_b), yaw_b, true,
                   Mode::external);
      w.attach(k, Face::long_rear, k + 1, Face::short_front);
    }
    for (int m = 1; group > 0 && m <= group + 1; ++m) {
      w.set_mode(m, Mode::external);
      w.set_passive(m, false);
    }
    const double dt = w.model().step;
    double first_touch = -1, last_touch = -1, dock_time = -1;
    while (w.time() < kMaxTime - dt / 2 && !w.exploded()) {
      const DockingStats before = w.docking_stats();
      w.step();
      if (trace && (first_touch >= 0 || !w.touching().empty()) && w.time() - first_touch < 0.3 + 1e-9) {
        // one line a step from the first touch: refusals of this step and the pair's relative pose
        const DockingStats& a = w.docking_stats();
        const BodyState A = w.body(0, Part::long_part), B = w.body(1, Part::long_part);
        const Vec3 rel = rotate(qconj(A.pose.q), B.pose.pos - A.pose.pos);
        std::fprintf(stderr,
                     "t %.3f touch %zu tested %llu face %llu d %llu l %llu delta %llu ok %llu  "
                     "B in A: x %.4f y %.4f yaw %.2f deg  vA %.4f vB %.4f\n",
                     w.time(), w.touching().size(), (unsigned long long)(a.tested - before.tested),
                     (unsigned long long)(a.refused_face - before.refused_face),
                     (unsigned long long)(a.refused_d - before.refused_d),
                     (unsigned long long)(a.refused_l - before.refused_l),
                     (unsigned long long)(a.refused_delta - before.refused_delta),
                     (unsigned long long)(a.accepted - before.accepted), rel[0], rel[1],
                     std::remainder(heading(B) - heading(A), 2 * kPi) * 180 / kPi, norm(A.linvel),
                     norm(B.linvel));
      }
      const bool a_touches = std::any_of(w.touching().begin(), w.touching().end(),
                                         [](const std::pair<int, int>& p) { return p.first == 0; });
      if (a_touches) {
        if (first_touch < 0) first_touch = w.time();
        last_touch = w.time();
      }
      if (dock_time < 0 && w.docks().size() > docks_at_start) dock_time = w.docks().back().time;
      if (first_touch >= 0 && w.time() - last_touch > kGap) break;
    }
    const json row = {{"model", s.world.model},
                      {"sets", g_sets},
                      {"encounter", e},
                      {"step", w.model().step},
                      {"touched", first_touch >= 0},
                      {"docked", dock_time >= 0},
                      {"dock_after", dock_time >= 0 ? dock_time - first_touch : -1.0},
                      {"touch_s", first_touch >= 0 ? last_touch - first_touch + dt : 0.0},
                      {"first_touch", first_touch},
                      {"exploded", w.exploded()}};
    std::printf("%s\n", row.dump().c_str());
  }
  std::fprintf(stderr, "cpu %.2f s\n", static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC);
  return 0;
}

// Paired windows: one assembly runs in model M; every W seconds (a whole number of world.canonical_interval, so
// that the run itself is not disturbed) its state is loaded into a world of each alternative (`--alt
// name:model[:key=value...]`: the same setting, seed and `--set`s, then the alternative's own), which runs the
// next W seconds from the same bodies, docks, modes and wandering streams; then M continues over the same W
// seconds. One JSON line per window: the docks each formed in it, classed by the two modules' groups at the
// window's start (free_free, free_group, group_group), and their times (s after the window's start). The last
// line sums the windows. A loaded world does not continue bit for bit under quickstep (it keeps solver state
// that no state carries: docs/world-format.md), so an alternative of model M without changes is the control:
// it differs from M only by that restart (docs/performance.md, "Paired windows").
struct Alt {
  std::string name, spec;
  Scenario scenario;
};

int windows(const Scenario& base, const std::string& setting, const std::vector<Alt>& alts, double w, double time) {
  const std::clock_t c0 = std::clock();
  auto world = make_assembly_world(base);
  const int n = world->module_count();
  const double interval = base.world.canonical_interval;
  if (!(interval > 0) || std::abs(w / interval - std::round(w / interval)) > 1e-9 || w < interval) {
    std::fprintf(stderr, "--windows: W must be a whole multiple of world.canonical_interval (%g s)\n", interval);
    return 2;
  }
  struct Tally {
    std::map<std::string, long> kinds;
    long more = 0, fewer = 0, differing = 0;
    double cpu = 0;
  };
  Tally ref_total;
  std::vector<Tally> alt_total(alts.size());
  std::vector<double> alt_step;  // the step each alternative takes (the fast model's own, with quickstep)
  for (const Alt& a : alts) alt_step.push_back(World(a.scenario).model().step);
  long windows_done = 0;
  while (world->time() < time - 1e-9 && !world->exploded()) {
    // a no-op at a multiple of the interval, where step() has just done it; at the start it would change the
    // run's first bits and make it differ from the same seed's run elsewhere (modloco_validate_fast run)
    if (world->steps() > 0) world->canonicalise();
    WorldState st = world->state();
    const double t0 = st.time;
    const std::size_t d0 = world->docks().size();
    const std::vector<int> group = group_ids(n, world->docks());
    auto in_group = [&](int m) { return group[m] != m || std::count(group.begin(), group.end(), m) > 1; };
    auto classify = [&](const std::vector<Dock>& docks, Tally& total) {
      json kinds = json::object(), times = json::array();
      for (std::size_t k = d0; k < docks.size(); ++k) {
        const bool ga = in_group(docks[k].a.module), gb = in_group(docks[k].b.module);
        const char* kind = ga && gb ? "group_group" : ga || gb ? "free_group" : "free_free";
        kinds[kind] = kinds.value(kind, 0) + 1;
        ++total.kinds[kind];
        times.push_back(std::round((docks[k].time - t0) * 1e4) / 1e4);
      }
      return json{{"docks", static_cast<long>(docks.size() - d0)}, {"kinds", kinds}, {"times", times}};
    };
    json alt_rows = json::object();
    for (std::size_t i = 0; i < alts.size(); ++i) {
      const std::clock_t ca = std::clock();
      WorldState sa = st;
      sa.steps = static_cast<std::uint64_t>(std::llround(t0 / alt_step[i]));
      World other(alts[i].scenario, sa);
      other.advance_to(t0 + w);
      alt_total[i].cpu += static_cast<double>(std::clock() - ca) / CLOCKS_PER_SEC;
      alt_rows[alts[i].name] = classify(other.docks(), alt_total[i]);
      alt_rows[alts[i].name]["exploded"] = other.exploded();
    }
    const std::clock_t cr = std::clock();
    world->advance_to(t0 + w);
    ref_total.cpu += static_cast<double>(std::clock() - cr) / CLOCKS_PER_SEC;
    const json r = classify(world->docks(), ref_total);
    for (std::size_t i = 0; i < alts.size(); ++i) {
      const json& a = alt_rows[alts[i].name];
      const long dr = r["docks"].get<long>(), da = a["docks"].get<long>();
      alt_total[i].more += da > dr;
      alt_total[i].fewer += da < dr;
      alt_total[i].differing += a["times"] != r["times"];
    }
    ++windows_done;
    std::printf("%s\n", json{{"t", t0}, {"ref", r}, {"alts", alt_rows}}.dump().c_str());
  }
  json alt_sum = json::object();
  for (std::size_t i = 0; i < alts.size(); ++i)
    alt_sum[alts[i].name] = {{"docks", alt_total[i].kinds},
                             {"windows_more", alt_total[i].more},
                             {"windows_fewer", alt_total[i].fewer},
                             {"windows_differing", alt_total[i].differing},
                             {"cpu_s", alt_total[i].cpu}};
  json specs = json::object();
  for (const Alt& a : alts) specs[a.name] = a.spec;
  const json sum = {{"summary", true},
                    {"model", base.world.model},
                    {"sets", g_sets},
                    {"setting", setting},
                    {"modules", n},
                    {"time", time},
                    {"d_max_cm", base.dock.d_max_cm},
                    {"l_max_cm", base.dock.l_max_cm},
                    {"delta_max_deg", base.dock.delta_max_deg},
                    {"alt_specs", specs},
                    {"seed", base.assembly.seed},
                    {"window", w},
                    {"windows", windows_done},
                    {"ref", {{"docks", ref_total.kinds}, {"cpu_s", ref_total.cpu}}},
                    {"alts", alt_sum},
                    {"exploded", world->exploded()},
                    {"cpu_s", static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC}};
  std::printf("%s\n", sum.dump().c_str());
  return 0;
}

// A docked chain left alone: `chain` modules, each one's short front holding the next one's long rear,
// stopped and holding their joints (mode 2), nothing else in the arena, the chain along `yaw`. After
// `kSettle` s, how far each module's long part moves and turns over the rest of `time` (net, per second). One
// JSON line: the mean over the modules, and the worst.
int still_chain(const Scenario& s, int chain, double time, double yaw) {
  constexpr double kSettle = 2;
  const std::clock_t c0 = std::clock();
  World w(s);
  for (int m = 0; m < chain; ++m)
    w.add_module(0.1 * m * std::cos(yaw), 0.1 * m * std::sin(yaw), yaw, true, Mode::external);
  for (int m = 0; m + 1 < chain; ++m) w.attach(m, Face::short_front, m + 1, Face::long_rear);
  for (int m = 0; m < chain; ++m) {
    w.set_mode(m, Mode::external);
    w.set_passive(m, false);
  }
  const double dt = w.model().step;
  std::vector<BodyState> from;
  while (w.time() < time - dt / 2 && !w.exploded()) {
    w.step();
    if (from.empty() && w.time() >= kSettle - dt / 2)
      for (int m = 0; m < chain; ++m) from.push_back(w.body(m, Part::long_part));
  }
  Mean speed, turn;
  double worst = 0;
  const double span = w.time() - kSettle;
  for (int m = 0; m < chain && !from.empty(); ++m) {
    const BodyState b = w.body(m, Part::long_part);
    const Vec3 dp = b.pose.pos - from[m].pose.pos;
    const double v = std::hypot(dp[0], dp[1]) / span;
    speed.add(v);
    worst = std::max(worst, v);
    turn.add(std::abs(std::remainder(heading(b) - heading(from[m]), 2 * kPi)) / span);
  }
  const json row = {{"model", s.world.model},
                    {"sets", g_sets},
                    {"chain", chain},
                    {"yaw", yaw},
                    {"time", time},
                    {"step", dt},
                    {"speed_m_per_s", speed.out()},
                    {"worst_speed_m_per_s", worst},
                    {"turn_rad_per_s", turn.out()},
                    {"exploded", w.exploded()},
                    {"cpu_s", static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC}};
  std::printf("%s\n", row.dump().c_str());
  return 0;
}

// One module alone, its wheels held at fixed rim speeds (mean `kMean`, the wanderers' starting speed, and a
// difference from 0 to wander.max_difference): after `kSettle` s, its yaw rate and speed over the rest of
// `time`, against the rates of wheels that roll without slipping (difference / track, mean). One JSON line per
// difference. A sharp, cheap view of how each model turns a wanderer.
int turning(const Scenario& s, double time) {
  constexpr double kSettle = 1, kMean = 0.05;
  const ModuleParams& mp = s.module;
  const double track = mp.width + 2 * mp.wheel_gap + mp.wheel_width;
  for (int k = 0; k <= 5; ++k) {
    const double diff = k * s.wander.max_difference / 5;
    const std::clock_t c0 = std::clock();
    World w(s);
    w.add_module(0, 0, 0, true, Mode::external);
    w.set_mode(0, Mode::external);
    const double left = kMean - diff / 2, right = kMean + diff / 2;  // right faster: turns left (+yaw)
    w.set_wheel_speed(0, 0, left / mp.wheel_radius);
    w.set_wheel_speed(0, 1, right / mp.wheel_radius);
    const double dt = w.model().step;
    bool started = false;
    double yaw = 0, last = 0, path = 0;
    Vec3 prev{0, 0, 0};
    while (w.time() < time - dt / 2 && !w.exploded()) {
      w.step();
      const BodyState b = w.body(0, Part::long_part);
      if (!started && w.time() >= kSettle - dt / 2) {
        started = true;
        last = heading(b);
        prev = b.pose.pos;
      } else if (started) {
        yaw += std::remainder(heading(b) - last, 2 * kPi);
        last = heading(b);
        const Vec3 d = b.pose.pos - prev;
        path += std::hypot(d[0], d[1]);
        prev = b.pose.pos;
      }
    }
    const double span = w.time() - kSettle;
    const json row = {{"model", s.world.model},
                      {"sets", g_sets},
                      {"difference_m_per_s", diff},
                      {"yaw_rate", yaw / span},
                      {"yaw_rate_rolling", diff / track},
                      {"speed", path / span},
                      {"speed_rolling", kMean},
                      {"time", time},
                      {"step", dt},
                      {"exploded", w.exploded()},
                      {"cpu_s", static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC}};
    std::printf("%s\n", row.dump().c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string model, setting = "S1";
  std::uint64_t seed = 1;
  int modules = 25;
  double time = 60;
  std::vector<std::string> sets;
  long encounter_count = 0, encounter_first = 0;
  bool trace = false;
  int group_target = 0;
  int still = 0;
  bool turn = false;
  double yaw_deg = 0;
  double window = 0;
  std::vector<std::string> alt_specs;
  using V = const std::string&;
  const bool ok = bench::read_flags(argc, argv, 1,
                                    {{"--model", [&](V v) { model = v; }},
                                     {"--setting", [&](V v) { setting = v; }},
                                     {"--seed", [&](V v) { seed = std::stoull(v); }},
                                     {"--modules", [&](V v) { modules = std::stoi(v); }},
                                     {"--time", [&](V v) { time = std::stod(v); }},
                                     {"--set", [&](V v) { sets.push_back(v); }},
                                     {"--encounters", [&](V v) { encounter_count = std::stol(v); }},
                                     {"--first", [&](V v) { encounter_first = std::stol(v); }},
                                     {"--trace", [&](V v) { trace = v == "1"; }},
                                     {"--group", [&](V v) { group_target = std::stoi(v); }},
                                     {"--still", [&](V v) { still = std::stoi(v); }},
                                     {"--yaw", [&](V v) { yaw_deg = std::stod(v); }},
                                     {"--turn", [&](V v) { turn = v == "1"; }},
                                     {"--windows", [&](V v) { window = std::stod(v); }},
                                     {"--alt", [&](V v) { alt_specs.push_back(v); }}});
  if (!ok) usage();
  g_sets = sets;
  const bench::Setting* st = bench::find_setting(setting);
  if ((model != "reference" && model != "fast") || !st) usage();
  const Scenario s = bench::validation_scenario(model, *st, modules, time, seed, sets);
  if (encounter_count > 0) return encounters(s, encounter_first, encounter_count, trace, group_target);
  if (still > 0) return still_chain(s, still, time, yaw_deg * kPi / 180);
  if (turn) return turning(s, time);
  if (window > 0) {
    // name:model[:key=value...]
    std::vector<Alt> alts;
    for (const std::string& spec : alt_specs) {
      std::vector<std::string> parts;
      for (std::size_t from = 0;;) {
        const std::size_t colon = spec.find(':', from);
        parts.push_back(spec.substr(from, colon - from));
        if (colon == std::string::npos) break;
        from = colon + 1;
      }
      if (parts.size() < 2 || parts[0].empty() || (parts[1] != "reference" && parts[1] != "fast")) usage();
      std::vector<std::string> all = sets;
      all.insert(all.end(), parts.begin() + 2, parts.end());
      alts.push_back({parts[0], spec, bench::validation_scenario(parts[1], *st, modules, time, seed, all)});
    }
    if (alts.empty()) usage();
    return windows(s, setting, alts, window, time);
  }

  const std::clock_t c0 = std::clock();
  auto world = make_assembly_world(s);
  const int n = world->module_count();
  const double dt = world->model().step;
  const auto per_second = static_cast<std::uint64_t>(std::llround(1.0 / dt));

  std::vector<int> group = group_ids(n, world->docks());
  std::size_t docks_seen = 0;
  std::map<std::pair<int, int>, Episode> open;
  std::map<std::string, std::pair<long, long>> episodes;  // kind -> (episodes, docked)
  std::map<std::string, double> touch_time;               // kind -> pair-seconds in contact
  std::vector<json> dock_list;
  std::vector<char> touched(static_cast<std::size_t>(n), 0);   // this second
  std::vector<char> was_free(static_cast<std::size_t>(n), 1);  // over this second
  std::vector<BodyState> at_second(static_cast<std::size_t>(n));
  for (int m = 0; m < n; ++m) at_second[m] = world->body(m, Part::long_part);
  Mean free_speed, free_turn, group_speed, group_speed_untouched, group_turn_untouched, free_inst_speed;
  std::vector<Mean> speed_by_minute;
  // net drift of docked modules over 10 untouched seconds in a row
  Mean group_drift_10s;
  std::vector<int> quiet_seconds(static_cast<std::size_t>(n), 0);
  std::vector<Vec3> quiet_from(static_cast<std::size_t>(n));

  auto kind_of = [&](int a, int b) -> std::string {
    const bool ga = group[a] != a || std::count(group.begin(), group.end(), a) > 1;
    const bool gb = group[b] != b || std::count(group.begin(), group.end(), b) > 1;
    if (ga && gb) return group[a] == group[b] ? "same" : "group_group";
    if (ga || gb) return "free_group";
    return "free_free";
  };
  json free_free =
      json::array();  // [duration s, docked, r m, heading rad, dock after s] per free-free episode
  auto close = [&](const Episode& e) {
    auto& c = episodes[e.kind];
    ++c.first;
    c.second += e.docked ? 1 : 0;
    if (e.kind == "free_free")
      free_free.push_back({e.last - e.start + dt, e.docked, e.r, e.heading, e.dock_after});
  };
  auto start = [&](int a, int b, double t) {
    const BodyState A = world->body(a, Part::long_part), B = world->body(b, Part::long_part);
    const Vec3 mid = 0.5 * (A.pose.pos + B.pose.pos);
    return Episode{t,
                   t,
                   kind_of(a, b),
                   false,
                   std::hypot(mid[0], mid[1]),
                   std::abs(std::remainder(heading(A) - heading(B), 2 * kPi))};
  };

  const auto end_step = static_cast<std::uint64_t>(std::llround(time / dt));
  while (world->steps() < end_step && !world->exploded()) {
    world->step();
    const double t = world->time();
    // touches of this step (pairs listed once per touching part pair)
    std::vector<std::pair<int, int>> pairs = world->touching();
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    for (const auto& p : pairs) {
      auto it = open.find(p);
      if (it == open.end()) it = open.emplace(p, start(p.first, p.second, t)).first;
      it->second.last = t;
      touch_time[it->second.kind] += dt;
      touched[p.first] = touched[p.second] = 1;
    }
    // new docks: mark the episode of their pair, then regroup
    if (world->docks().size() != docks_seen) {
      for (std::size_t k = docks_seen; k < world->docks().size(); ++k) {
        const Dock& d = world->docks()[k];
        const std::pair<int, int> p{std::min(d.a.module, d.b.module), std::max(d.a.module, d.b.module)};
        std::string kind = kind_of(p.first, p.second);
        if (auto it = open.find(p); it != open.end()) {
          it->second.docked = true;
          it->second.dock_after = d.time - it->second.start;
        }
        // where it happened, and how many other modules the free one (the lower id if both are free, none if
        // neither is) touches at this step
        const Vec3 mid = 0.5 * (world->body(p.first, Part::long_part).pose.pos +
                                world->body(p.second, Part::long_part).pose.pos);
        const bool first_free =
            group[p.first] == p.first && std::count(group.begin(), group.end(), p.first) == 1;
        const bool second_free =
            group[p.second] == p.second && std::count(group.begin(), group.end(), p.second) == 1;
        const int w = first_free ? p.first : second_free ? p.second : -1;
        const auto others = std::count_if(pairs.begin(), pairs.end(), [&](const std::pair<int, int>& q) {
          return w >= 0 && q != p && (q.first == w || q.second == w);
        });
        dock_list.push_back({{"t", d.time},
                             {"kind", kind},
                             {"r", std::hypot(mid[0], mid[1])},
                             {"other_touches", others},
                             {"a", d.a.module},
                             {"b", d.b.module},
                             {"fa", static_cast<int>(d.a.face)},
                             {"fb", static_cast<int>(d.b.face)}});
      }
      docks_seen = world->docks().size();
      group = group_ids(n, world->docks());
    }
    for (auto it = open.begin(); it != open.end();) {
      if (t - it->second.last > kGap) {
        close(it->second);
        it = open.erase(it);
      } else {
        ++it;
      }
    }
    for (int m = 0; m < n; ++m)
      if (world->mode(m) != Mode::wander) was_free[m] = 0;
    if (world->steps() % per_second == 0) {
      // a group counts as touched when any of its members touched anything this second
      std::vector<char> group_touched(static_cast<std::size_t>(n), 0);
      for (int m = 0; m < n; ++m)
        if (touched[m]) group_touched[group[m]] = 1;
      const auto minute = static_cast<std::size_t>(t / 60.0 - 1e-9);
      if (speed_by_minute.size() <= minute) speed_by_minute.resize(minute + 1);
      for (int m = 0; m < n; ++m) {
        const BodyState b = world->body(m, Part::long_part);
        const Vec3 dp = b.pose.pos - at_second[m].pose.pos;
        const double v = std::hypot(dp[0], dp[1]);
        double dh = heading(b) - heading(at_second[m]);
        dh = std::remainder(dh, 2 * kPi);
        const bool in_group = group[m] != m || std::count(group.begin(), group.end(), m) > 1;
        if (was_free[m] && !in_group && !touched[m]) {
          free_speed.add(v);
          free_turn.add(std::abs(dh));
          free_inst_speed.add(std::hypot(b.linvel[0], b.linvel[1]));
        } else if (!in_group || world->mode(m) != Mode::external) {
          quiet_seconds[m] = 0;
        }
        if (in_group && world->mode(m) == Mode::external) {
          group_speed.add(v);
          speed_by_minute[minute].add(v);
          if (!group_touched[group[m]]) {
            group_speed_untouched.add(v);
            group_turn_untouched.add(std::abs(dh));
            if (quiet_seconds[m]++ == 0) quiet_from[m] = at_second[m].pose.pos;
            if (quiet_seconds[m] == 10) {
              const Vec3 net = b.pose.pos - quiet_from[m];
              group_drift_10s.add(std::hypot(net[0], net[1]) / 10);
              quiet_seconds[m] = 0;
            }
          } else {
            quiet_seconds[m] = 0;
          }
        }
        at_second[m] = b;
        touched[m] = 0;
        was_free[m] = 1;
      }
    }
  }
  for (const auto& [p, e] : open) close(e);
  const double cpu = static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;

  const DockingStats& ds = world->docking_stats();
  json ep = json::object();
  for (const auto& [k, c] : episodes)
    ep[k] = {{"episodes", c.first}, {"docked", c.second}, {"touch_s", touch_time[k]}};
  json minutes = json::array();
  for (const Mean& m : speed_by_minute) minutes.push_back(m.out());
  const json row = {{"model", model},
                    {"sets", g_sets},
                    {"setting", setting},
                    {"seed", seed},
                    {"modules", modules},
                    {"time", time},
                    {"step", dt},
                    {"docks", dock_list},
                    {"episodes", ep},
                    {"free_free", free_free},
                    {"docking_tests",
                     {{"tested", ds.tested},
                      {"accepted", ds.accepted},
                      {"refused_face", ds.refused_face},
                      {"refused_d", ds.refused_d},
                      {"refused_l", ds.refused_l},
                      {"refused_delta", ds.refused_delta}}},
                    {"free_speed_1s", free_speed.out()},
                    {"free_speed_inst", free_inst_speed.out()},
                    {"free_turn_1s", free_turn.out()},
                    {"group_speed_1s", group_speed.out()},
                    {"group_speed_untouched_1s", group_speed_untouched.out()},
                    {"group_turn_untouched_1s", group_turn_untouched.out()},
                    {"group_drift_untouched_10s", group_drift_10s.out()},
                    {"group_speed_by_minute", minutes},
                    {"exploded", world->exploded()},
                    {"cpu_s", cpu}};
  std::printf("%s\n", row.dump().c_str());
  return 0;
}
