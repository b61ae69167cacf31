// On-line learning runs: SPSA and the seed's §4.2 random search choose the next parameter set from the rewards of
// the windows so far; the run writes its log, genomes and an atomic checkpoint after every window.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "modloco/config.hpp"
#include "modloco/files.hpp"
#include "modloco/learn.hpp"
#include "modloco/plot.hpp"
#include "modloco/rng.hpp"
#include "modloco/trajectory.hpp"
#include "modloco/version.hpp"
#include "modloco/world_file.hpp"
#include "learn/harmonic_genes.hpp"

namespace modloco {

namespace {

using nlohmann::json;
constexpr const char* kCheckpointFormat = "modloco-learn-checkpoint";
constexpr int kCheckpointVersion = 1;
constexpr const char* kLogHeader =
    "window,time_s,checks_s,probe,reward,best,distance,mean_amplitude,theta_step,verdict\n";
// with the from-rest check, two columns more: what it scored (empty where it did not run) and its verdict
constexpr const char* kVerifiedLogHeader =
    "window,time_s,checks_s,probe,reward,best,distance,mean_amplitude,theta_step,verdict,rest,rest_verdict\n";
const char* log_header(const LearnSettings& ls) {
  return ls.verify == LearnVerify::off ? kLogHeader : kVerifiedLogHeader;
}

using harmonic_genes::is_amplitude;
using harmonic_genes::is_phase;
using harmonic_genes::wrap;

std::string fmt(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.6f", v);
  return b;
}

// the verdict is always quoted in the learning log (docs/learning.md), unlike csv_field, which quotes when needed
std::string csv_quoted(const std::string& s) {
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

json rng_json(const Rng& r) {
  json a = json::array();
  for (std::uint64_t w : r.state()) a.push_back(w);
  return a;
}
void rng_from(Rng& r, const json& a) {
  Rng::State st{};
  for (std::size_t i = 0; i < st.size(); ++i) st[i] = a.at(i).get<std::uint64_t>();
  r.set_state(st);
}

json settings_json(const LearnSettings& ls) {
  json j = {{"method", to_string(ls.method)}, {"seed", ls.seed},       {"window", ls.window},
            {"window_step_checks", ls.window_step_checks},
            {"reward_time", ls.reward_time},  {"sigma", ls.sigma},     {"gain", ls.gain},
            {"perturbation", ls.perturbation}, {"max_step", ls.max_step}};
  if (ls.perturb.kind != Perturbation::Kind::none) {  // absent otherwise: the files of a run without one unchanged
    j["perturb"] = to_string(ls.perturb);
    j["perturb_at"] = ls.perturb_at;
  }
  if (ls.budget_counts_checks) j["budget_counts_checks"] = true;  // likewise: only where it was asked for
  if (ls.verify != LearnVerify::off) j["verify"] = to_string(ls.verify);  // off: the identity of earlier versions
  if (ls.record) j["record"] = ls.record_file;
  if (ls.remeasure != 0) j["remeasure"] = ls.remeasure;  // both absent at 0: the identity of earlier versions
  if (ls.restart != 0) j["restart"] = ls.restart;
  if (ls.start_amplitude != 0) j["start_amplitude"] = ls.start_amplitude;
  return j;
}

// --- the replay of a learning run (docs/learning.md, "Replay")

// windows sampled over the budget, besides the best so far: the file stays at about this many segments + 1
constexpr int kRecordedSamples = 8;

// what the replay keeps between windows; `every`, `kept` and `best_window` go into the checkpoint
struct ReplayState {
  std::uint64_t every = 1;                  // window w is sampled when w % every == 0 (window 0 always)
  std::vector<std::uint64_t> kept;          // the windows in the file, in the order run
  std::int64_t best_window = -1;            // the best honest window's index (-1: none yet)
  std::vector<TrajectorySegment> segments;  // parallel to kept
  std::vector<std::array<double, 3>> series;  // per window: learning time (s), reward, best so far, as logged

  json to_json() const { return {{"every", every}, {"kept", kept}, {"best_window", best_window}}; }
  void from_json(const json& j) {
    every = j.at("every").get<std::uint64_t>();
    kept = j.at("kept").get<std::vector<std::uint64_t>>();
    best_window = j.at("best_window").get<std::int64_t>();
    if (every == 0) throw std::runtime_error("record.every is 0");
  }
};

// the page's record of the run: every window's time and rewards, and which window each segment shows
std::string replay_learning(const ReplayState& rs, const LearnSettings& ls) {
  json w = json::array();
  for (const auto& [t, r, b] : rs.series) w.push_back({t, r, b});
  return json{{"method", to_string(ls.method)},
              {"reward_time", ls.reward_time},
              {"window", ls.window},
              {"columns", {"time_s", "reward", "best"}},
              {"windows", w},
              {"segments", rs.kept}}
      .dump();
}

std::string replay_bytes(std::vector<TrajectorySegment> segments, std::string learning, const std::string& hash) {
  Trajectory t;
  t.program = std::string("modloco ") + version();
  t.config_hash = hash;
  t.segments = std::move(segments);
  t.learning = std::move(learning);
  return encode_trajectory(t);
}

std::string segment_name(std::uint64_t w, double time, double reward, double reward_time, const std::string& verdict) {
  char when[40], buf[160];
  if (time < 120)
    std::snprintf(when, sizeof when, "%.0f s", time);
  else
    std::snprintf(when, sizeof when, "%.1f min", time / 60);
  std::snprintf(buf, sizeof buf, "learning window %llu at %s: %.2f m / %g s", static_cast<unsigned long long>(w),
                when, reward, reward_time);
  std::string name = buf;
  if (!verdict.empty()) name += " (" + verdict.substr(0, verdict.find(':')) + ")";
  return name;
}

// the recorder sees a window's full-step run
struct WindowRecorder final : GaitObserver {
  WindowRecorder(Recorder& r, const std::vector<int>& shown) : rec(r), ids(shown) {}
  void begin(const World& w) override { rec.begin(w, "window", ids); }
  void step(const World& w) override { rec.observe(w); }
  void end(const World& w) override { rec.end(w); }
  Recorder& rec;
  const std::vector<int>& ids;
};

json perturbation_json(const Perturbation& p) {
  return {{"kind", to_string(p)},    {"seed", p.seed},
          {"frozen", p.frozen},      {"clear_centre", p.clear_centre},
          {"clear_radius", p.clear_radius}};
}
Perturbation perturbation_from(const json& j) {
  Perturbation p = parse_perturbation(j.at("kind").get<std::string>());
  p.seed = j.at("seed").get<std::uint64_t>();
  p.frozen = j.at("frozen").get<std::array<double, 2>>();
  p.clear_centre = j.at("clear_centre").get<Vec3>();
  p.clear_radius = j.at("clear_radius").get<double>();
  return p;
}

// what the learners know between windows; all of it goes into the checkpoint
struct LearnerState {
  std::vector<double> theta;  // spsa: the estimate; random: the best point
  double theta_reward = -1;   // random: the reward theta earned (-1: not measured yet); the mean with remeasure
  std::uint64_t theta_measures = 0;  // random: how many windows that mean is over
  std::uint64_t stall = 0;    // random: windows since theta last changed (LearnSettings::restart)
  std::uint64_t restarts = 0; // random: fresh starts so far
  bool again = false;         // random: this window re-measures theta (set by propose, read by learn)
  std::uint64_t iteration = 0;
  bool minus_next = false;    // spsa: the plus probe of this iteration has run
  std::vector<int> delta;     // spsa: the iteration's perturbation directions
  double plus_reward = 0;
  std::vector<double> plus, candidate;
  Rng rng;                    // spsa: the perturbation directions
  std::vector<Rng> module_rngs;  // random: one stream per module, as the off-line `random` has
  std::uint64_t windows = 0;
  double spent = 0;           // simulated seconds of the moving group, exploded windows included
  double check_seconds = 0;   // simulated seconds of the finer-step re-runs
  double best = 0;
  std::vector<double> best_genes;
  double best_time = 0;
  std::uint64_t log_rows = 0;
  bool perturbed = false;     // the world was changed (LearnSettings::perturb)

  json to_json() const {
    json m = json::array();
    for (const Rng& r : module_rngs) m.push_back(rng_json(r));
    return {{"theta", theta},         {"theta_reward", theta_reward},   {"iteration", iteration},
            {"minus_next", minus_next}, {"delta", delta},                 {"plus_reward", plus_reward},
            {"plus", plus},           {"rng", rng_json(rng)},           {"module_rngs", m},
            {"windows", windows},     {"spent", spent},                 {"check_seconds", check_seconds},
            {"best", best},           {"best_genes", best_genes},       {"best_time", best_time},
            {"log_rows", log_rows}};
  }
  // only with a perturbation, so that a run without one writes the checkpoint it always wrote
  // likewise the re-measurement and restart state only with remeasure or restart
  json to_json(bool with_perturbation, const ReplayState* replay, bool with_search) const {
    json j = to_json();
    if (with_perturbation) j["perturbed"] = perturbed;
    if (with_search) {
      j["theta_measures"] = theta_measures;
      j["stall"] = stall;
      j["restarts"] = restarts;
    }
    if (replay) j["record"] = replay->to_json();
    return j;
  }
  void from_json(const json& j) {
    theta = j.at("theta").get<std::vector<double>>();
    theta_reward = j.at("theta_reward").get<double>();
    iteration = j.at("iteration").get<std::uint64_t>();
    minus_next = j.at("minus_next").get<bool>();
    delta = j.at("delta").get<std::vector<int>>();
    plus_reward = j.at("plus_reward").get<double>();
    plus = j.at("plus").get<std::vector<double>>();
    rng_from(rng, j.at("rng"));
    module_rngs.clear();
    for (const json& r : j.at("module_rngs")) {
      module_rngs.emplace_back();
      rng_from(module_rngs.back(), r);
    }
    windows = j.at("windows").get<std::uint64_t>();
    spent = j.at("spent").get<double>();
    check_seconds = j.at("check_seconds").get<double>();
    best = j.at("best").get<double>();
    best_genes = j.at("best_genes").get<std::vector<double>>();
    best_time = j.at("best_time").get<double>();
    log_rows = j.at("log_rows").get<std::uint64_t>();
    perturbed = j.value("perturbed", false);
    theta_measures = j.value("theta_measures", std::uint64_t{0});
    stall = j.value("stall", std::uint64_t{0});
    restarts = j.value("restarts", std::uint64_t{0});
  }
};

class Learner {
 public:
  Learner(const LearnSettings& ls, std::vector<std::size_t> blocks) : ls_(ls), blocks_(std::move(blocks)) {}

  void start(LearnerState& st) const {
    Rng init(derive_seed(ls_.seed, 0, "learn-start"));
    st.theta.resize(blocks_.back());
    draw(init, st.theta);
    st.rng = Rng(derive_seed(ls_.seed, 0, "learn-spsa"));
    for (std::size_t m = 0; m + 1 < blocks_.size(); ++m)
      st.module_rngs.emplace_back(derive_seed(ls_.seed, m, "learn-random"));
  }

  // a start (or restart) point: uniform in [0, 1]^D, the amplitude genes in [start_amplitude, 1]
  void draw(Rng& r, std::vector<double>& theta) const {
    for (std::size_t k = 0; k < theta.size(); ++k) {
      const double u = r.uniform();
      theta[k] = is_amplitude(k) ? ls_.start_amplitude + (1 - ls_.start_amplitude) * u : u;
    }
  }

  // the next parameter set to run, and what to call it in the log
  std::string propose(LearnerState& st) const {
    const std::size_t n = st.theta.size();
    st.candidate = st.theta;
    if (ls_.method == LearnMethod::random) {
      st.again = false;
      if (st.theta_reward < 0) return "start";
      if (ls_.restart > 0 && st.stall >= static_cast<std::uint64_t>(ls_.restart)) {
        // stuck: a fresh point, measured in this window and taken whatever it earns, as the start is
        ++st.restarts;
        Rng fresh(derive_seed(ls_.seed, st.restarts, "learn-restart"));
        draw(fresh, st.theta);
        st.theta_reward = -1;
        st.theta_measures = 0;
        st.stall = 0;
        st.candidate = st.theta;
        return "restart";
      }
      if (ls_.remeasure > 0 && (st.windows + 1) % static_cast<std::uint64_t>(ls_.remeasure) == 0) {
        st.again = true;  // the candidate is theta itself
        return "again";
      }
      for (std::size_t m = 0; m + 1 < blocks_.size(); ++m)
        for (std::size_t k = blocks_[m]; k < blocks_[m + 1]; ++k) {
          const double x = st.theta[k] + ls_.sigma * st.module_rngs[m].normal();
          st.candidate[k] = harmonic_genes::into_range(k, x);
        }
      return "probe";
    }
    if (!st.minus_next) {
      st.delta.resize(n);
      for (int& d : st.delta) d = st.rng.bernoulli(0.5) ? 1 : -1;
    }
    const double sign = st.minus_next ? -1 : 1;
    for (std::size_t k = 0; k < n; ++k) {
      const double x = st.theta[k] + sign * ls_.perturbation * st.delta[k];
      st.candidate[k] = is_phase(k) ? wrap(x) : std::clamp(x, 0.0, 1.0);
    }
    return st.minus_next ? "minus" : "plus";
  }

  // learn from the reward the candidate earned; returns how far theta moved (RMS over the genes)
  double learn(LearnerState& st, double reward) const {
    const std::size_t n = st.theta.size();
    const std::vector<double> before = st.theta;
    if (ls_.method == LearnMethod::random) {
      if (st.again) {
        // the mean of every window theta ran (a window in which a check fired counts with its 0)
        const double runs = static_cast<double>(st.theta_measures);
        st.theta_reward = (st.theta_reward * runs + reward) / (runs + 1);
        ++st.theta_measures;
        ++st.stall;
        st.again = false;
      } else if (reward > st.theta_reward) {
        st.theta = st.candidate;
        st.theta_reward = reward;
        st.theta_measures = 1;
        st.stall = 0;
      } else {
        ++st.stall;
      }
    } else if (!st.minus_next) {
      st.plus = st.candidate;
      st.plus_reward = reward;
      st.minus_next = true;
    } else {
      // gradient estimate over the probes' real separation (a clamped gene moved less than 2c; a phase wrapped)
      for (std::size_t k = 0; k < n; ++k) {
        const double sep = is_phase(k) ? 2 * ls_.perturbation * st.delta[k] : st.plus[k] - st.candidate[k];
        if (std::abs(sep) < 1e-12) continue;
        const double step = std::clamp(ls_.gain * (st.plus_reward - reward) / sep, -ls_.max_step, ls_.max_step);
        const double x = st.theta[k] + step;
        st.theta[k] = is_phase(k) ? wrap(x) : std::clamp(x, 0.0, 1.0);
      }
      st.minus_next = false;
      ++st.iteration;
    }
    double sq = 0;
    for (std::size_t k = 0; k < n; ++k) {
      double d = st.theta[k] - before[k];
      if (is_phase(k)) d -= std::round(d);
      sq += d * d;
    }
    return std::sqrt(sq / static_cast<double>(n));
  }

 private:
  const LearnSettings& ls_;
  std::vector<std::size_t> blocks_;
};

std::string plot_script(double total_seconds, double reward_time) {
  const bool minutes = total_seconds >= 120;
  std::ostringstream s;
  s << "set datafile separator ','\n"
    << "set title 'on-line learning: speed of each window and the best so far'\n"
    << "set xlabel 'simulated learning time (" << (minutes ? "min" : "s") << ")'\n"
    << "set ylabel 'speed (m/s)'\n"
    << "set grid\nset key top left\n"
    << "plot 'log.csv' skip 1 using ($2/" << (minutes ? 60 : 1) << "):($5/" << fmt(reward_time)
    << ") with points pt 7 ps 0.4 lc rgb '#9ecae1' title 'window (0: a check fired)', \\\n"
    << "     'log.csv' skip 1 using ($2/" << (minutes ? 60 : 1) << "):($6/" << fmt(reward_time)
    << ") with steps lw 2 lc rgb '#08519c' title 'best so far'\n";
  return s.str();
}

// keep the header and the rows the checkpoint knows; a row after them belongs to a window that is run again
void trim_log(const std::filesystem::path& p, std::uint64_t rows, const char* header) {
  std::string text;
  try {
    text = read_file(p);
  } catch (const std::exception&) {
    throw OutputDirError(p.string() + ": missing: cannot resume without the log the checkpoint continues");
  }
  if (text.rfind(header, 0) != 0) throw OutputDirError(p.string() + ": not a modloco learning log of this run");
  std::size_t pos = 0;
  for (std::uint64_t line = 0; line < rows + 1; ++line) {
    const std::size_t nl = text.find('\n', pos);
    if (nl == std::string::npos)
      throw OutputDirError(p.string() + ": has fewer rows than the checkpoint's " + std::to_string(rows));
    pos = nl + 1;
  }
  if (pos != text.size()) write_file_atomic(p, text.substr(0, pos));
}

double mean_amplitude(const Scenario& s, const WorldState& group, const std::vector<double>& genes) {
  const Wiring w = wire_group(static_cast<int>(group.modules.size()), group.docks);
  const Gait g = decode(w, Encoding::harmonic, genes, s.locomotion, s.module.joint_limit - s.locomotion.angle_margin);
  double sum = 0;
  for (const OscGene& o : g.osc) sum += o.amplitude;
  return sum / static_cast<double>(g.osc.size());
}

}  // namespace

LearnResult run_learning(const Scenario& s, const WorldState& group, const std::string& group_source,
                         const LearnSettings& ls, double budget, const std::filesystem::path& dir, bool resume,
                         const std::function<bool(const LearnStep&)>& keep_going) {
  if (const std::string why = ls.problem(); !why.empty()) throw std::invalid_argument("learn: " + why);
  if (!std::isfinite(budget) || budget <= 0) throw std::invalid_argument("learn: the budget must be positive");
  const std::filesystem::path checkpoint = dir / "checkpoint", log = dir / "log.csv";
  if (resume && !std::filesystem::exists(checkpoint))
    throw OutputDirError(checkpoint.string() + ": no checkpoint to resume from (drop --resume to start afresh)");
  if (!resume && std::filesystem::exists(checkpoint))
    throw OutputDirError(dir.string() +
                         " already holds a checkpoint: resume it with --resume, or choose another folder");

  const Wiring wiring = wire_group(static_cast<int>(group.modules.size()), group.docks);
  const Learner learner(ls, genome_blocks(wiring, Encoding::harmonic));
  const std::string hash = config_hash(s);
  const std::string group_text = world_to_text(group, "");
  const json identity = {{"settings", settings_json(ls)},
                         {"config_hash", hash},
                         {"group_hash", std::to_string(fnv1a(group_text))}};
  LearnerState st;
  std::unique_ptr<MovingGroup> moving;
  ReplayState replay;
  const std::filesystem::path replay_file = dir / ls.record_file;
  const std::filesystem::path pending_file = dir / (ls.record_file + ".pending");
  // the kept windows of a resumed run: from the replay file, and the last kept one from the pending file when the
  // run was killed before it rewrote the replay file. Then the replay file is made whole again at once (before a
  // new pending file can replace the old one).
  auto resume_replay = [&](ReplayState& rs) {
    std::map<std::uint64_t, TrajectorySegment> have;
    auto take = [&](const std::filesystem::path& p, const char* key) {
      if (!std::filesystem::exists(p)) return;
      try {
        Trajectory t = decode_trajectory(read_file(p, kMaxTrajectoryBytes));
        const json l = json::parse(t.learning.empty() ? std::string("{}") : t.learning);
        const std::vector<std::uint64_t> idx = l.at(key).get<std::vector<std::uint64_t>>();
        for (std::size_t i = 0; i < idx.size() && i < t.segments.size(); ++i) have[idx[i]] = std::move(t.segments[i]);
      } catch (const std::exception& e) {
        throw OutputDirError(p.string() + ": cannot continue the replay from it: " + e.what());
      }
    };
    take(replay_file, "segments");
    take(pending_file, "pending");
    for (std::uint64_t w : rs.kept) {
      const auto it = have.find(w);
      if (it == have.end())
        throw OutputDirError(replay_file.string() + ": does not hold window " + std::to_string(w) +
                             ", which the checkpoint's replay keeps");
      rs.segments.push_back(it->second);
    }
    // the series of every window, from the log the checkpoint continues
    const std::string text = read_file(log);
    std::size_t pos = text.find('\n') + 1;
    while (pos < text.size()) {
      const std::size_t nl = text.find('\n', pos);
      const std::string row = text.substr(pos, nl - pos);
      std::vector<std::string> f;
      for (std::size_t a = 0; f.size() < 6;) {
        const std::size_t c = row.find(',', a);
        f.push_back(row.substr(a, c - a));
        if (c == std::string::npos) break;
        a = c + 1;
      }
      if (f.size() < 6) throw OutputDirError(log.string() + ": a row with fewer than 6 fields");
      rs.series.push_back({std::stod(f[1]), std::stod(f[4]), std::stod(f[5])});
      pos = nl + 1;
    }
    write_file_atomic(replay_file, replay_bytes(rs.segments, replay_learning(rs, ls), hash));
    std::filesystem::remove(pending_file);
  };
  const std::vector<int> shown = [&] {
    std::vector<int> ids = ls.record_ids;
    if (ids.empty())
      for (std::size_t m = 0; m < group.modules.size(); ++m) ids.push_back(static_cast<int>(m));
    return ids;
  }();
  if (ls.record && shown.size() != group.modules.size())
    throw std::invalid_argument("learn: record_ids names " + std::to_string(shown.size()) + " modules, the group has " +
                                std::to_string(group.modules.size()));
  if (resume) {
    json cp;
    try {
      cp = json::parse(read_file(checkpoint));
      if (cp.at("format") != kCheckpointFormat || cp.at("version") != kCheckpointVersion)
        throw std::runtime_error("not a version " + std::to_string(kCheckpointVersion) + " learning checkpoint");
    } catch (const std::exception& e) {
      throw OutputDirError(checkpoint.string() + ": " + e.what());
    }
    // A perturbation that has not struck yet may be chosen afresh on resume: the run up to it is the same, so one
    // learning run can be copied and branched into several perturbations (bench/perturb_race.py).
    auto without_perturbation = [](json j) {
      if (j.is_object() && j.contains("settings") && j["settings"].is_object()) {
        j["settings"].erase("perturb");
        j["settings"].erase("perturb_at");
      }
      return j;
    };
    const bool struck = cp.contains("learner") && cp["learner"].is_object() && cp["learner"].value("perturbed", false);
    const json theirs = struck ? cp : without_perturbation(cp);
    const json ours = struck ? identity : without_perturbation(identity);
    for (const auto& [key, value] : ours.items())
      if (theirs.value(key, json()) != value) {
        // a run made before the from-rest check existed has no "verify": it continues as it began
        const bool older = key == "settings" && value.contains("verify") && theirs.value(key, json()).is_object() &&
                           !theirs[key].contains("verify");
        throw OutputDirError(checkpoint.string() + ": made with other " + key +
                             " than this run's (resume with the same group, scenario and options" +
                             (struck ? ", the perturbation included: it has struck" : "") +
                             (older ? "; it was made without the from-rest check: resume it with --verify off" : "") +
                             ")");
      }
    try {
      st.from_json(cp.at("learner"));
      MovingGroup::Snapshot snap;
      snap.world = world_from_text(cp.at("world").get<std::string>(), checkpoint.string());
      if (!cp.at("running").is_null()) snap.running = cp.at("running").get<std::vector<double>>();
      snap.settled_height = cp.at("settled_height").get<double>();
      snap.airborne = cp.at("airborne").get<double>();
      if (cp.contains("phase_offsets")) snap.phase_offsets = cp.at("phase_offsets").get<std::vector<double>>();
      if (cp.contains("perturbation")) snap.perturbation = perturbation_from(cp.at("perturbation"));
      moving = std::make_unique<MovingGroup>(s, group, snap);
    } catch (const std::exception& e) {
      throw OutputDirError(checkpoint.string() + ": damaged: " + e.what());
    }
    trim_log(log, st.log_rows, log_header(ls));
    if (ls.record) {
      try {
        replay.from_json(cp.at("learner").at("record"));
      } catch (const std::exception& e) {
        throw OutputDirError(checkpoint.string() + ": damaged: no replay state: " + e.what());
      }
      resume_replay(replay);
    }
  } else {
    prepare_output_dir(dir);
    write_file_atomic(log, log_header(ls));
    learner.start(st);
    moving = std::make_unique<MovingGroup>(s, group);
    st.spent = s.locomotion.settle;
    if (ls.record) {
      const double per_window = s.locomotion.transition + ls.window;
      const double expected = std::ceil(std::max(0.0, budget - st.spent) / per_window);
      replay.every = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::ceil(expected / kRecordedSamples)));
    }
  }

  const json meta_base = {{"group", group_source},
                          {"group_modules", group.modules.size()},
                          {"encoding", to_string(Encoding::harmonic)},
                          {"config", dump_toml(s)},
                          {"config_hash", hash},
                          {"version", version()},
                          {"learn", settings_json(ls)}};
  auto genome = [&](const std::vector<double>& genes, double reward, double at, const char* what,
                    double rest = -1) {
    json meta = meta_base;
    meta["online_reward"] = reward >= 0 ? json(reward) : json(nullptr);
    if (rest >= 0) meta["rest_reward"] = rest;  // the from-rest check's score, m per reward_time
    meta["found_at_s"] = at;
    return json{{"genes", genes}, {"info", what}, {"meta", meta}}.dump(2) + "\n";
  };

  LearnResult result;
  result.resumed = resume;
  bool stopped = false;
  const bool perturbing = ls.perturb.kind != Perturbation::Kind::none;
  auto counted = [&] { return st.spent + (ls.budget_counts_checks ? st.check_seconds : 0); };
  while (counted() < budget && !stopped) {
    if (perturbing && !st.perturbed && st.spent >= ls.perturb_at) {
      Perturbation p = ls.perturb;
      p.seed = derive_seed(ls.seed, 0, "learn-perturb");
      moving->perturb(p);
      st.perturbed = true;
    }
    const std::string probe = learner.propose(st);
    Recorder rec(RecordSettings{}, std::string("modloco ") + version(), hash);
    WindowRecorder watch(rec, shown);
    const WindowResult r = moving->run_window(st.candidate, ls.window, ls.reward_time, ls.window_step_checks,
                                              st.best, ls.record ? &watch : nullptr);
    st.spent += s.locomotion.transition + ls.window;
    st.check_seconds += r.check_seconds;
    ++st.windows;
    bool better = r.verdict.empty() && r.reward > st.best;
    double earned = r.reward;          // what the learner is told the window earned
    std::string verdict = r.verdict;   // the log's verdict: why `earned` is 0
    double rest = -1;                  // the from-rest score (m per reward_time; -1: not checked)
    std::string rest_verdict;
    // a re-measured best point passed from rest already with the score that is the best: checking it again
    // would find the same (evaluate_genes is deterministic)
    if (better && probe == "again" && st.candidate == st.best_genes) better = false;
    if (better && ls.verify != LearnVerify::off) {
      // the candidate best scored again from rest, as `modloco evaluate` scores its best.json; its simulated
      // time counts with the finer-step re-runs' (docs/learning.md, "Confirmed from rest")
      const Evaluation ev = evaluate_genes(s, group, Encoding::harmonic, st.candidate);
      st.check_seconds += ev.sim_seconds;
      rest = ev.rejected ? 0 : ev.fitness * ls.reward_time / s.locomotion.eval_time;
      rest_verdict = ev.rejected ? ev.reason : std::string();
      better = !ev.rejected && rest > st.best;
      if (ev.rejected && ls.verify == LearnVerify::learner) {
        earned = 0;
        verdict = "from rest: " + ev.reason;
      }
    }
    if (better) {
      st.best = ls.verify == LearnVerify::off ? r.reward : rest;
      st.best_genes = st.candidate;
      st.best_time = st.spent;
    }
    const double moved = learner.learn(st, earned);
    std::string row = std::to_string(st.windows - 1) + "," + fmt(st.spent) + "," + fmt(st.check_seconds) + "," +
                      probe + "," + fmt(earned) + "," + fmt(st.best) + "," + fmt(r.distance) + "," +
                      fmt(mean_amplitude(s, group, st.candidate)) + "," + fmt(moved) + "," + csv_quoted(verdict);
    if (ls.verify != LearnVerify::off)
      row += "," + (rest >= 0 ? fmt(rest) : std::string()) + "," + csv_quoted(rest_verdict);
    append_file_durably(log, row + "\n");
    ++st.log_rows;
    if (better)
      write_file_atomic(dir / "best.json",
                        ls.verify == LearnVerify::off
                            ? genome(st.best_genes, st.best, st.best_time,
                                     "the parameters of the best honest window on-line; modloco evaluate re-scores "
                                     "them off-line")
                            : genome(st.best_genes, r.reward, st.best_time,
                                     "the parameters of the best window that passed on-line and from rest "
                                     "(modloco evaluate's check); best = its from-rest score",
                                     rest));
    write_file_atomic(dir / "final.json", genome(st.theta, st.theta_reward, st.spent,
                                                 ls.method == LearnMethod::spsa
                                                     ? "SPSA's estimate theta at the end (never measured as such)"
                                                     : "the random search's current best at the end"));
    // the replay: window 0 and every `every`-th window stay; the best so far stays until a better one replaces it.
    // A newly kept window goes to the pending file before the checkpoint, so a kill before the replay file is
    // rewritten loses nothing.
    bool replay_changed = false;
    if (ls.record) {
      const std::uint64_t w = st.windows - 1;
      // the values as the log has them (6 decimals), so that a resumed run, which reads them back, writes the same
      replay.series.push_back({std::stod(fmt(st.spent)), std::stod(fmt(earned)), std::stod(fmt(st.best))});
      const bool sampled = w % replay.every == 0;
      if ((sampled || better) && !rec.trajectory().segments.empty()) {
        TrajectorySegment seg = rec.trajectory().segments.front();
        seg.name = segment_name(w, st.spent, earned, ls.reward_time, verdict);
        if (better && replay.best_window >= 0 && static_cast<std::uint64_t>(replay.best_window) % replay.every != 0) {
          const auto at = std::find(replay.kept.begin(), replay.kept.end(),
                                    static_cast<std::uint64_t>(replay.best_window));
          if (at != replay.kept.end()) {
            replay.segments.erase(replay.segments.begin() + (at - replay.kept.begin()));
            replay.kept.erase(at);
          }
        }
        if (better) replay.best_window = static_cast<std::int64_t>(w);
        replay.kept.push_back(w);
        replay.segments.push_back(seg);
        write_file_atomic(pending_file, replay_bytes({seg}, json{{"pending", {w}}}.dump(), hash));
        replay_changed = true;
      } else if (better) {
        replay.best_window = static_cast<std::int64_t>(w);  // (no frames: refused before any physics)
      }
    }
    const MovingGroup::Snapshot snap = moving->snapshot();
    json cp = {{"format", kCheckpointFormat},
                     {"version", kCheckpointVersion},
                     {"settings", identity["settings"]},
                     {"config_hash", hash},
                     {"group_hash", identity["group_hash"]},
                     {"learner", st.to_json(perturbing, ls.record ? &replay : nullptr,
                                            ls.remeasure != 0 || ls.restart != 0)},
                     {"world", world_to_text(snap.world, hash)},
                     {"running", snap.running ? json(*snap.running) : json(nullptr)},
                     {"settled_height", snap.settled_height},
                     {"airborne", snap.airborne}};
    if (!snap.phase_offsets.empty()) cp["phase_offsets"] = snap.phase_offsets;  // closed loop only
    if (snap.perturbation.kind != Perturbation::Kind::none) cp["perturbation"] = perturbation_json(snap.perturbation);
    write_file_atomic(checkpoint, cp.dump() + "\n");
    if (replay_changed) {
      write_file_atomic(replay_file, replay_bytes(replay.segments, replay_learning(replay, ls), hash));
      std::filesystem::remove(pending_file);
    }
    if (keep_going) {
      LearnStep step{st.windows - 1, st.spent, st.best, &r, st.check_seconds};
      stopped = !keep_going(step);
    }
  }
  plot_with_gnuplot(dir, "progress", plot_script(st.spent, ls.reward_time));
  if (ls.record)  // with every window's rewards so far (the file is rewritten above only when a segment is kept)
    write_file_atomic(replay_file, replay_bytes(replay.segments, replay_learning(replay, ls), hash));
  result.windows = st.windows;
  result.check_seconds = st.check_seconds;
  result.time = st.spent;
  result.best = st.best;
  result.best_genes = st.best_genes;
  result.final_genes = st.theta;
  result.finished = counted() >= budget;
  return result;
}

}  // namespace modloco
