// The demo: the main job in one command (docs/demo.md). Modules assemble (recorded); the largest group is
// stood without wheels and its oscillators are wired from its dock graph; a gait is learned on a budget of
// simulated time; the best gait is run again, recorded, as the trajectory's second segment. The folder gets
// the files of every stage, replay.html (assembly, then the learned gait) and summary.json.
//
// Stages reuse what a killed run finished: a stage is done when its last file exists (world.json, group.json,
// the optimiser's finished best.json, summary.json), and the optimisation resumes from its checkpoint. Every
// stage reads its inputs back from the folder, in a fresh run as in a resumed one, so both end with the same
// bytes.
#include <signal.h>
#include <sys/resource.h>

#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>

#include "modloco/config.hpp"
#include "modloco/experiments.hpp"
#include "modloco/files.hpp"
#include "modloco/group.hpp"
#include "modloco/learn.hpp"
#include "modloco/optim/gait_problem.hpp"
#include "modloco/run_lock.hpp"
#include "modloco/version.hpp"
#include "modloco/world_file.hpp"

namespace modloco {

namespace {

using nlohmann::json;
namespace fs = std::filesystem;

constexpr const char* kGaitSegment = "learned gait";
constexpr const char* kLearningReplay = "learning.mlt";  // on-line: the learning's sampled windows (docs/learning.md)
constexpr int kStages = 4;

double wall_now() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

// user + system time of this process and of every child it has waited for (worker processes, gnuplot)
double cpu_now() {
  double t = 0;
  for (int who : {RUSAGE_SELF, RUSAGE_CHILDREN}) {
    rusage u{};
    getrusage(who, &u);
    t += static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
  }
  return t;
}

// wall and CPU time per stage, in timing.json (kept apart from summary.json, which holds results only and is
// byte-identical from run to run)
class Timing {
 public:
  explicit Timing(fs::path file) : file_(std::move(file)) {
    if (fs::exists(file_)) {
      try {
        doc_ = json::parse(read_file(file_));
      } catch (const std::exception&) {
        doc_ = json::object();  // a damaged timing file only loses the earlier times
      }
    }
    if (!doc_.is_object() || !doc_.contains("stages") || !doc_["stages"].is_object())
      doc_ = {{"stages", json::object()}};
    doc_["note"] =
        "wall and CPU seconds (user + system, modloco and its worker processes) of the process that ran each "
        "stage; a stage finished by an earlier process keeps that process's times";
  }
  void begin() {
    wall0_ = wall_now();
    cpu0_ = cpu_now();
  }
  void end(const std::string& stage, bool resumed) {
    const double wall = wall_now() - wall0_, cpu = cpu_now() - cpu0_;
    doc_["stages"][stage] = {{"wall_seconds", std::round(wall * 100) / 100},
                             {"cpu_seconds", std::round(cpu * 100) / 100},
                             {"resumed", resumed}};
    write_file_atomic(file_, doc_.dump(1) + "\n");
  }
  double wall(const std::string& stage) const { return get(stage, "wall_seconds"); }
  double cpu(const std::string& stage) const { return get(stage, "cpu_seconds"); }

 private:
  double get(const std::string& stage, const char* key) const {
    const auto& st = doc_["stages"];
    if (!st.contains(stage) || !st[stage].contains(key)) return -1;
    return st[stage][key].get<double>();
  }
  fs::path file_;
  json doc_;
  double wall0_ = 0, cpu0_ = 0;
};

// rough wall time of the optimisation, from how fast this machine runs the assembly: measured here, a
// simulated second of an n-module group walking (exact solver) costs about 1.25 n times a simulated second of
// one module wandering (docs/demo.md). Under --budget-stop step the budget is overshot by up to one step, so this
// is a floor.
constexpr double kGaitPerAssembly = 1.25;

// what a folder's demo.json must match for the run to continue there
json identity(const Scenario& s, const std::string& algo, double budget, bool online, double window,
              optim::BudgetStop stop) {
  json id = {{"format", "modloco demo"},     {"version", 1},
             {"modloco_version", version()}, {"config_hash", config_hash(s)},
             {"seed", s.assembly.seed},      {"modules", s.assembly.modules},
             {"time", s.assembly.time},      {"algo", algo},
             {"budget_seconds", budget},     {"config", dump_toml(s)}};
  if (online) {  // only then: an off-line demo's demo.json is what it always was
    id["learn"] = "online";
    id["window"] = window;
  } else if (stop == optim::BudgetStop::exact) {  // a demo made before the rule existed finished its steps
    id["budget_stop"] = optim::budget_stop_name(stop);
  }
  return id;
}

// SIGINT/SIGTERM during the on-line learning: stop at the next window boundary (its checkpoint written); a second
// signal acts as usual (the off-line optimiser's driver does the same for its steps)
volatile std::sig_atomic_t g_learn_stop = 0;
extern "C" void on_learn_signal(int sig) {
  g_learn_stop = 1;
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  ::sigemptyset(&dfl.sa_mask);
  ::sigaction(sig, &dfl, nullptr);
}
class LearnSignalGuard {
 public:
  LearnSignalGuard() {
    g_learn_stop = 0;
    struct sigaction sa {};
    sa.sa_handler = on_learn_signal;
    ::sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    ::sigaction(SIGINT, &sa, &old_int_);
    ::sigaction(SIGTERM, &sa, &old_term_);
  }
  ~LearnSignalGuard() {
    ::sigaction(SIGINT, &old_int_, nullptr);
    ::sigaction(SIGTERM, &old_term_, nullptr);
  }
  LearnSignalGuard(const LearnSignalGuard&) = delete;
  LearnSignalGuard& operator=(const LearnSignalGuard&) = delete;

 private:
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

// the scenario keys whose values differ between the config text of a demo.json and `s`: "key is value" pairs
// joined by "and" (the old values), and the new values; none when the old config cannot be read (another
// version's keys)
struct ConfigDifference {
  std::string was, is;
  int keys = 0;
};

ConfigDifference config_difference(const json& old_config, const Scenario& s) {
  if (!old_config.is_string()) return {};
  Scenario before;
  try {
    apply_toml(before, old_config.get<std::string>(), "demo.json (config)");
  } catch (const ConfigError&) {
    return {};
  }
  ConfigDifference d;
  for (const ParamInfo& p : parameter_table()) {
    const std::string a = get_param(before, p.key), b = get_param(s, p.key);
    if (a == b) continue;
    d.was += (d.keys ? " and " : "") + p.key + " is " + a;
    d.is += (d.keys ? " and " : "") + b;
    ++d.keys;
  }
  return d;
}

// the folder: a fresh one, or one this same demo started (then it continues); anything else is refused
bool check_folder(const fs::path& out, const json& id, const Scenario& s, bool resume) {
  const fs::path state = out / "demo.json";
  if (!fs::exists(state)) {
    if (resume)
      throw OutputDirError(state.string() + ": no demo to resume here (drop --resume to start one)");
    if (fs::exists(out) && fs::is_directory(out) && !fs::is_empty(out))
      throw OutputDirError(
          out.string() +
          " holds files that modloco demo did not start (no demo.json): choose another folder");
    return false;
  }
  json old;
  try {
    old = json::parse(read_file(state));
  } catch (const std::exception& e) {
    throw OutputDirError(state.string() + ": not a demo state file: " + e.what());
  }
  for (const char* key : {"learn", "window"})  // an on-line demo's keys, absent from an off-line demo's identity
    if (old.contains(key) && !id.contains(key))
      throw OutputDirError(out.string() + " holds a demo whose " + key + " is " + old[key].dump() +
                           ", this one is off-line (no --learn online): rerun with the options it was started "
                           "with, or choose another folder");
  if (id.contains("budget_stop") != old.contains("budget_stop") && !id.contains("learn"))
    throw OutputDirError(out.string() + " holds a demo whose optimiser stops " +
                         (old.contains("budget_stop") ? "exactly at its budget" : "at the end of a step") +
                         ": rerun with --budget-stop " + (old.contains("budget_stop") ? "exact" : "step") +
                         ", or choose another folder");
  for (auto it = id.begin(); it != id.end(); ++it) {
    if (it.key() == "config") continue;  // the hash covers it; its text would make an unreadable message
    if (it.key() == "config_hash" && old.contains("config_hash") && old["config_hash"] != it.value()) {
      // two hashes tell nobody what to change: name the options whose values differ
      const ConfigDifference d = config_difference(old.value("config", json()), s);
      if (d.keys > 0)
        throw OutputDirError(out.string() + " holds a demo whose " + d.was + ", this one's " +
                             (d.keys == 1 ? "is " : "are ") + d.is + " (config " + old["config_hash"].dump() +
                             ", this one's " + it.value().dump() +
                             "): rerun with the options it was started with, or choose another folder");
    }
    if (!old.contains(it.key()) || old[it.key()] != it.value())
      throw OutputDirError(out.string() + " holds a demo whose " + it.key() + " is " +
                           (old.contains(it.key()) ? old[it.key()].dump() : std::string("missing")) +
                           ", this one's is " + it.value().dump() +
                           ": rerun with the options it was started with, or choose another folder");
  }
  return true;
}

json checks_json(const Evaluation& ev, const LocomotionParams& L) {
  json c = {
      {"rise", {{"value", ev.max_rise}, {"max", L.max_rise}, {"unit", "m"}}},
      {"vertical_speed", {{"value", ev.max_vertical_speed}, {"max", L.max_vertical_speed}, {"unit", "m/s"}}},
      {"airborne", {{"value", ev.max_airborne}, {"max", L.max_airborne}, {"unit", "s"}}},
      {"penetration", {{"value", ev.max_depth}, {"max", L.max_depth}, {"unit", "m"}}},
      {"joint_excess", {{"value", ev.max_joint_excess}, {"max", L.max_joint_excess}, {"unit", "rad"}}},
      {"dock_shift", {{"value", ev.max_dock_gap}, {"max", L.max_dock_gap}, {"unit", "m"}}},
      {"solver_messages", {{"value", ev.solver_messages}, {"max", 0}}}};
  json finer = json::array();
  for (const Evaluation::FinerRun& r : ev.finer_runs)
    finer.push_back({{"step", r.step}, {"distance", r.distance}, {"unit", "m"}});
  c["finer_steps"] = {{"runs", finer}, {"tolerance", L.half_step_tolerance}};
  if (ev.finer_runs.empty())
    c["finer_steps"]["note"] = "not run: locomotion.step_checks 0, distance at most locomotion.half_step_min, or rejected before";
  return c;
}

// the recorder sees the best gait's run
struct RecordingObserver final : GaitObserver {
  RecordingObserver(Recorder& r, std::vector<int> shown) : rec(r), ids(std::move(shown)) {}
  void begin(const World& w) override { rec.begin(w, kGaitSegment, ids); }
  void step(const World& w) override { rec.observe(w); }
  void end(const World& w) override { rec.end(w); }
  Recorder& rec;
  std::vector<int> ids;
};

json read_json(const fs::path& p) {
  try {
    return json::parse(read_file(p));
  } catch (const json::exception& e) {
    throw std::runtime_error(p.string() + ": " + e.what());
  }
}

// what the group stage decided
struct GroupChoice {
  std::string status;                  // "ok", "single module", "not a tree"
  std::vector<int> modules;            // ids in the assembly
  std::vector<std::vector<int>> ties;  // other groups of the same size
  std::size_t docks = 0;
};

GroupChoice choose_group(const WorldState& assembled, const Scenario& s, WorldState& stood) {
  GroupChoice c;
  const auto gs = world_groups(assembled);
  c.modules = gs.front();  // largest first; among equals the one holding the lowest module id
  for (std::size_t i = 1; i < gs.size() && gs[i].size() == gs.front().size() && gs.front().size() > 1; ++i)
    c.ties.push_back(gs[i]);
  if (c.modules.size() < 2) {
    c.status = "single module";
    return c;
  }
  stood = stand_group(s.module, sub_world(assembled, c.modules));
  c.docks = stood.docks.size();
  c.status = is_tree(stood) ? "ok" : "not a tree";
  return c;
}

std::string list_text(const std::vector<int>& v) {
  std::string t;
  for (int m : v) {
    if (!t.empty()) t += ' ';
    t += std::to_string(m);
  }
  return t;
}

}  // namespace

DemoResult run_demo(const DemoSettings& o, const DemoEvents& events) {
  const auto stage = [&](int k, const std::string& name, const std::string& what) {
    if (events.stage) events.stage(k, kStages, name, what);
  };
  const auto update = [&](double fraction, const std::string& detail, double rest) {
    if (events.update) events.update(fraction, detail, rest);
  };
  const auto done = [&](const std::string& what) {
    if (events.done) events.done(what);
  };
  const auto note = [&](const std::string& what) {
    if (events.note) events.note(what);
  };
  const Scenario& s = o.scenario;
  const double budget = o.budget_seconds;
  // on-line learning drives harmonic oscillators (Eq 4.1), whatever its method
  const Encoding encoding = o.online ? Encoding::harmonic : optim::default_encoding(o.algo);
  const fs::path& out = o.out;
  const json id = identity(s, o.algo, budget, o.online, o.window, o.budget_stop);
  const bool continuing = check_folder(out, id, s, o.resume);
  prepare_output_dir(out);
  const RunLock lock(out, "demo");  // one demo at a time in a folder (docs/hardening.md, "Run folders")
  if (!continuing) write_file_atomic(out / "demo.json", id.dump(1) + "\n");
  Timing timing(out / "timing.json");
  DemoResult result;
  if (continuing) note("continuing the demo in " + out.string() + " (finished stages are reused)");
  if (fs::exists(out / "summary.json")) {
    note("this demo is complete: " + (out / "summary.json").string());
    result.status = DemoResult::Status::already_complete;
    return result;
  }
  const std::uint64_t seed = s.assembly.seed;
  double rest_estimate = -1;  // wall seconds of the stages after the current one

  // --- 1. assembly, recorded
  const double module_seconds = s.assembly.modules * s.assembly.time;
  if (fs::exists(out / "world.json") && fs::exists(out / "trajectory.mlt")) {
    stage(1, "assemble", "reused (world.json is there)");
  } else {
    stage(1, "assemble",
                   std::to_string(s.assembly.modules) + " modules for " +
                       optim::format_duration(s.assembly.time) + " simulated, recorded");
    timing.begin();
    const double t0 = wall_now();
    auto world = make_assembly_world(s);
    Recorder rec(RecordSettings{}, std::string("modloco ") + version(), config_hash(s));
    rec.begin(*world, "assembly");
    const AssemblyRun r = run_assembly(
        *world, s.assembly.time,
        [&](double f) {
          const auto gs = groups(world->module_count(), world->docks());
          const double largest = static_cast<double>(gs.empty() ? 1 : gs.front().size());
          // the optimisation's wall time, guessed from this machine's speed on the assembly
          const double per_module_second = f > 1e-3 ? (wall_now() - t0) / (f * module_seconds) : -1;
          const double rest = per_module_second > 0
                                  ? budget * kGaitPerAssembly * std::max(2.0, largest) * per_module_second
                                  : -1;
          char buf[96];
          std::snprintf(buf, sizeof buf, "t=%.0f/%.0f s  docks=%zu  largest group %d", world->time(),
                        s.assembly.time, world->docks().size(), static_cast<int>(largest));
          update(f, buf, rest);
        },
        rec.observer());
    rec.end(*world);
    const std::string traj = rec.encode();
    write_file_atomic(out / "trajectory.mlt", traj);
    write_file_atomic(out / "replay.html", o.replay_page(traj));  // the assembly alone, until the gait is added
    if (!write_assembly_files(out, s, *world, r, true))
      note("gnuplot failed; metrics.gp is left in " + out.string());
    timing.end("assemble", false);
    const AssemblyMetrics& m = r.final_metrics;
    char buf[160];
    std::snprintf(buf, sizeof buf, "%d docks, %d groups, largest %d modules%s (replay.html shows it already)",
                  m.docks, m.components, m.largest_group, r.exploded ? ", EXPLODED" : "");
    done(buf);
  }
  const json metrics = read_json(out / "metrics.json");

  // --- 2. the largest group, stood without wheels, its oscillators wired from its dock graph
  stage(2, "group", "the largest group, without wheels, wired from its dock graph");
  timing.begin();
  const WorldState assembled = load_world_file(out / "world.json");
  WorldState stood;
  const GroupChoice choice = choose_group(assembled, s, stood);
  const bool exploded = metrics.value("exploded", false);
  std::string stop_reason;
  if (exploded)
    stop_reason = "the assembly exploded (" + metrics.value("explosion", std::string()) + ")";
  else if (choice.status == "single module")
    stop_reason = "no group formed: the largest group is a single module";
  else if (choice.status == "not a tree")
    stop_reason = "the largest group (modules " + list_text(choice.modules) +
                  ") has a cycle in its dock graph; the seed's wiring is for trees";
  std::optional<WorldState> group;
  if (stop_reason.empty()) {
    write_file_atomic(out / "group.json", world_to_text(stood, ""));
    // read back as every locomotion command reads a group file, so that modloco evaluate sees the same group
    group = optim::gait_group_from_text(read_file(out / "group.json"), "group.json", s);
    const Wiring w = wire_group(static_cast<int>(group->modules.size()), group->docks);
    done(std::to_string(choice.modules.size()) + " modules (" + list_text(choice.modules) + "), " +
                  std::to_string(choice.docks) + " docks, " + std::to_string(w.neighbours.size()) +
                  " oscillators, " + std::to_string(genome_size(w, encoding, parse_phase_genome(s.locomotion.phase_genome))) + " genes (" +
                  to_string(encoding) + ")" +
                  (choice.ties.empty() ? ""
                                       : "; " + std::to_string(choice.ties.size()) +
                                             " other group(s) as large: the one with the lowest module id"));
  } else {
    done(stop_reason + ": no gait to learn; the replay shows the assembly only");
  }
  timing.end("group", false);

  // --- 3. learn a gait
  json gait = nullptr;
  std::optional<LearnResult> learned;  // on-line
  if (group && o.online) {
    // modloco learn on the group in this folder (log.csv, best.json, final.json, progress.*, checkpoint), its
    // budget counting the finer-step re-runs as the optimiser's does; the sampled windows go to learning.mlt
    LearnSettings ls;
    ls.method = parse_learn_method(o.algo);
    ls.seed = seed;
    ls.window = o.window;
    ls.budget_counts_checks = true;
    ls.record = true;
    ls.record_file = kLearningReplay;
    ls.record_ids = choice.modules;
    const bool resumed = fs::exists(out / "checkpoint");
    bool finished = false;
    if (resumed) {
      try {
        const json l = read_json(out / "checkpoint").at("learner");
        finished = l.at("spent").get<double>() + l.at("check_seconds").get<double>() >= budget;
      } catch (const std::exception&) {
        finished = false;  // run_learning says what is wrong with it
      }
    }
    stage(3, "learn",
          finished ? "reused (the learning's checkpoint has spent its budget)"
                   : o.algo + " on-line for " + optim::format_duration(budget) +
                         " simulated (finer-step re-runs counted)" + (resumed ? ", resumed from its checkpoint" : ""));
    if (!finished) timing.begin();
    LearnResult r;
    {
      const LearnSignalGuard guard;
      r = run_learning(s, *group, "group.json", ls, budget, out, resumed, [&](const LearnStep& st) {
        const double spent = st.time + st.check_seconds;
        char buf[128];
        std::snprintf(buf, sizeof buf, "%s simulated (%s of it re-runs)  best window %.3f m  %llu windows",
                      optim::format_duration(spent).c_str(), optim::format_duration(st.check_seconds).c_str(),
                      st.best, static_cast<unsigned long long>(st.window + 1));
        update(std::min(1.0, spent / budget), buf, -1);
        return g_learn_stop == 0;
      });
    }
    if (!r.finished) {
      done("interrupted; the checkpoint holds every finished window: rerun the same command to continue");
      result.status = DemoResult::Status::interrupted;
      return result;
    }
    if (!finished) {
      timing.end("learn", resumed);
      char buf[160];
      std::snprintf(buf, sizeof buf, "best window %.4f m / %g s after %llu windows, %s simulated", r.best,
                    ls.reward_time, static_cast<unsigned long long>(r.windows),
                    optim::format_duration(r.time + r.check_seconds).c_str());
      done(buf);
    }
    learned = r;
    // the best honest window's genes; none when every window was refused: then the learner's last point
    gait = read_json(out / (fs::exists(out / "best.json") ? "best.json" : "final.json"));
  } else if (group) {
    const fs::path best_file = out / "best.json";
    const bool resumed = fs::exists(out / "checkpoint");
    bool finished = false;
    if (resumed && fs::exists(best_file)) {
      const json b = read_json(best_file);
      finished = b.value("status", std::string()) == "complete";
    }
    stage(3, "optimise",
                   finished ? "reused (best.json is complete)"
                            : o.algo + " for " + optim::format_duration(budget) + " simulated" +
                                  (resumed ? ", resumed from its checkpoint" : ""));
    if (!finished) {
      timing.begin();
      optim::Settings settings;
      settings.algo = o.algo;
      settings.seed = seed;
      settings.budget_seconds = budget;
      settings.budget_stop = o.budget_stop;
      json meta = {{"group", "group.json"},
                   {"group_modules", group->modules.size()},
                   {"assembly_modules", choice.modules},
                   {"encoding", to_string(encoding)},
                   {"config", dump_toml(s)},
                   {"config_hash", config_hash(s)},
                   {"version", version()},
                   {"demo", true}};
      settings.meta_json = meta.dump();
      settings.lock_folder = false;  // the demo holds its folder's lock already
      settings.note = note;  // a budget smaller than one population (docs/optimisers.md, "Budgets")
      const optim::Problem problem = optim::gait_problem(s, *group, encoding);
      optim::RunResult r;
      {
        auto evaluator = optim::make_local_evaluator(problem, o.jobs);
        const double t0 = wall_now();
        double s0 = -1;
        r = optim::run_optimisation(
            problem, *evaluator, settings, out, resumed, [&](const optim::Progress& p) {
              if (s0 < 0) s0 = p.sim_seconds;
              // the last stage runs one evaluation (and its half-step check) at this pace
              const double pace = p.sim_seconds > s0 ? (wall_now() - t0) / (p.sim_seconds - s0) : -1;
              rest_estimate = pace > 0 ? 1.5 * pace * problem.sim_seconds : -1;
              char buf[128];
              std::snprintf(buf, sizeof buf, "%s simulated  best %.3f m  %llu evaluations",
                            optim::format_duration(p.sim_seconds).c_str(), p.best_fitness,
                            static_cast<unsigned long long>(p.evaluations));
              update(p.fraction, buf, rest_estimate);
            });
      }  // the workers are reaped here, so their CPU time is counted
      if (r.status == optim::RunStatus::interrupted) {
        done(
            "interrupted; the checkpoint holds every finished step: rerun the same command to continue");
        result.status = DemoResult::Status::interrupted;
        return result;
      }
      timing.end("optimise", resumed);
      char buf[160];
      std::snprintf(buf, sizeof buf, "best %.4f m after %llu evaluations, %s simulated", r.best.fitness,
                    static_cast<unsigned long long>(r.evaluations),
                    optim::format_duration(r.sim_seconds).c_str());
      done(buf);
    }
    gait = read_json(best_file);
  }

  // --- 4. the best gait again, recorded; the replay, the summary
  stage(4, "replay",
                 group ? "the best gait again, recorded as the second segment" : "the assembly only");
  timing.begin();
  Trajectory traj = decode_trajectory(read_file(out / "trajectory.mlt", kMaxTrajectoryBytes));
  traj.segments.resize(1);  // the assembly (a killed earlier pass may have added the gait already)
  json best = nullptr;
  if (group) {
    std::vector<double> genes;
    for (const auto& g : gait.at("genes")) genes.push_back(g.get<double>());
    Recorder rec(traj.settings, traj.program, traj.config_hash);
    RecordingObserver watch(rec, choice.modules);
    const Evaluation ev = evaluate_genes(s, *group, encoding, genes, &watch);
    if (learned) {  // on-line: the learning's sampled windows between the assembly and the learned gait
      const Trajectory lt = decode_trajectory(read_file(out / kLearningReplay, kMaxTrajectoryBytes));
      for (const TrajectorySegment& seg : lt.segments) traj.segments.push_back(seg);
      traj.learning = lt.learning;
    }
    if (!rec.trajectory().segments.empty())
      traj.segments.push_back(rec.trajectory().segments.front());
    else
      note("the best gait was refused before any physics (" + ev.reason + "): nothing to replay");
    best = {{"distance", ev.distance},
            {"fitness", ev.fitness},
            {"accepted", !ev.rejected},
            {"reason", ev.rejected ? ev.reason : ""},
            {"checks", checks_json(ev, s.locomotion)},
            {"evaluation_sim_seconds", ev.sim_seconds}};
    // on-line, best.json holds no off-line fitness: this run is its off-line score (modloco evaluate's)
    const bool same = learned || ev.fitness == gait.at("fitness").get<double>();
    if (learned) {
      best["genome"] = fs::exists(out / "best.json") ? "best.json" : "final.json";
      best["online_reward"] = gait.at("meta").at("online_reward");
      best["note"] = "the genes of the best honest window on-line, scored off-line from rest (modloco evaluate)";
    } else {
      best["recorded_run_equals_best_json"] = same;
    }
    if (!same)
      throw std::runtime_error("the recorded run of the best gait scored " + json(ev.fitness).dump() +
                               " where best.json says " + gait.at("fitness").dump() +
                               ": the evaluation is not pure");
  }
  const std::string traj_bytes = encode_trajectory(traj);
  write_file_atomic(out / "trajectory.mlt", traj_bytes);
  const std::string page = o.replay_page(traj_bytes);
  write_file_atomic(out / "replay.html", page);

  json segments = json::array();
  for (const auto& seg : traj.segments)
    segments.push_back({{"name", seg.name},
                        {"modules", seg.modules.size()},
                        {"frames", seg.frames()},
                        {"start", seg.times.empty() ? 0.0 : seg.times.front()},
                        {"end", seg.times.empty() ? 0.0 : seg.times.back()},
                        {"docking_events", seg.events.size()}});
  json summary;
  summary["format"] = "modloco demo summary";
  summary["version"] = 1;
  summary["modloco_version"] = version();
  summary["seed"] = seed;
  summary["config_hash"] = config_hash(s);
  summary["config"] = dump_toml(s);
  summary["status"] = stop_reason.empty() ? "complete" : "stopped after the assembly: " + stop_reason;
  json am = json::object();
  for (const char* k : {"modules", "sim_time", "steps", "exploded", "explosion", "components",
                        "mean_group_size", "mean_connections_per_module", "docks", "largest_group",
                        "singletons", "mean_docked_group_size", "groups"})
    if (metrics.contains(k)) am[k] = metrics[k];
  summary["assembly"] = am;
  summary["group"] = {
      {"status", choice.status},
      {"rule", "the largest group; among groups as large, the one holding the lowest module id"},
      {"modules", choice.modules},
      {"size", choice.modules.size()},
      {"docks", choice.docks},
      {"tied_with", choice.ties}};
  if (group && learned) {
    const Wiring w = wire_group(static_cast<int>(group->modules.size()), group->docks);
    summary["group"]["oscillators"] = w.neighbours.size();
    summary["group"]["couplings"] = w.pairs.size();
    summary["group"]["file"] = "group.json";
    summary["optimisation"] = nullptr;
    summary["learning"] = {
        {"stage", "learn"},
        {"mode", "online"},
        {"method", o.algo},
        {"encoding", to_string(encoding)},
        {"genes", gait.at("genes").size()},
        {"window", o.window},
        {"budget", o.budget},
        {"budget_seconds", budget},
        {"budget_counts", "the group's learning time and the finer-step re-runs of its windows"},
        {"windows", learned->windows},
        {"learning_seconds", learned->time},
        {"check_seconds", learned->check_seconds},
        {"status", "complete"},
        {"best_online_reward", learned->best},
        {"best_found_at_s", gait.at("meta").at("found_at_s")},
        {"replay", kLearningReplay}};
    summary["best_gait"] = best;
  } else if (group) {
    const Wiring w = wire_group(static_cast<int>(group->modules.size()), group->docks);
    summary["group"]["oscillators"] = w.neighbours.size();
    summary["group"]["couplings"] = w.pairs.size();
    summary["group"]["file"] = "group.json";
    summary["optimisation"] = {{"algo", gait.at("algo")},
                               {"encoding", to_string(encoding)},
                               {"genes", gait.at("genes").size()},
                               {"budget", o.budget},
                               {"budget_seconds", budget},
                               {"evaluations", gait.at("evaluations")},
                               {"sim_seconds", gait.at("sim_seconds")},
                               {"steps", gait.at("steps")},
                               {"status", gait.at("status")},
                               {"found_at", gait.at("found_at")},
                               {"best_fitness", gait.at("fitness")},
                               {"best_info", gait.at("info")}};
    summary["best_gait"] = best;
  } else {
    summary["optimisation"] = nullptr;
    summary["best_gait"] = nullptr;
  }
  summary["trajectory"] = {{"file", "trajectory.mlt"}, {"bytes", traj_bytes.size()}, {"segments", segments}};
  summary["replay"] = {{"file", "replay.html"}, {"bytes", page.size()}};
  summary["timing"] =
      "timing.json (wall and CPU seconds per stage; not in this file, which is the same from run to "
      "run)";
  json files = json::array();
  for (const char* f :
       {"demo.json", "world.json", "metrics.json", "metrics.csv", "metrics.png", "metrics.svg", "metrics.gp",
        "group.json", "log.csv", "best.json", "final.json", "checkpoint", "progress.png", "progress.svg",
        "progress.gp", kLearningReplay, "trajectory.mlt", "replay.html", "timing.json"})
    if (fs::exists(out / f)) files.push_back(f);
  files.push_back("summary.json");
  summary["files"] = files;
  timing.end("replay", false);
  write_file_atomic(out / "summary.json", summary.dump(1) + "\n");
  done("wrote trajectory.mlt (" + std::to_string(traj.segments.size()) +
                " segments) and replay.html");

  for (const char* st : {"assemble", "group", "optimise", "learn", "replay"})
    if (timing.cpu(st) > 0) result.cpu_seconds += timing.cpu(st);
  result.stop_reason = stop_reason;
  result.exploded = exploded;
  result.group = choice.modules;
  result.group_text = list_text(choice.modules);
  if (best.is_object()) {
    result.has_best = true;
    result.best_distance = best["distance"].get<double>();
    result.best_accepted = best["accepted"].get<bool>();
    result.best_reason = best["reason"].get<std::string>();
  }
  return result;
}

}  // namespace modloco
