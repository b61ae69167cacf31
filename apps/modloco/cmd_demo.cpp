// modloco demo: the main job in one command (docs/demo.md). The pipeline is the library's run_demo
// (modloco/experiments.hpp: stages, resume rules, the group's choice, the summary); this file parses the
// options, shows the stages' progress on stderr and prints the outcome.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>

#include "commands.hpp"
#include "modloco/config.hpp"
#include "modloco/experiments.hpp"
#include "modloco/learn.hpp"
#include "modloco/optim/driver.hpp"
#include "replay.hpp"

namespace modloco::cli {

namespace {

/// the default budget: chosen so that the whole default demo takes about 5 minutes on an idle 2-core machine
/// (docs/demo.md has the measurement behind it)
constexpr const char* kDefaultBudget = "20m";

struct DemoOptions {
  ScenarioFlags flags;
  std::string out;
  // kept as text and set through the parameter table, so range errors name the key; empty: the scenario's
  // value (25 modules, 300 s, seed 1 unless --config or --set say otherwise)
  std::string modules, time, seed;
  std::string algo, budget = kDefaultBudget;  // algo empty: sa off-line, random on-line
  std::string budget_stop = "exact";
  std::string learn = "offline";
  double window = 10;
  unsigned jobs = 2;
  bool resume = false;
};

double wall_now() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

std::string clock_text(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "--:--";
  const long s = std::lround(seconds);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%ld:%02ld", s / 60, s % 60);
  return buf;
}

// Progress of the demo on stderr: a line when a stage starts and ends, always; in between a live line with
// the stage's ETA and the whole demo's (a terminal), or a line every tenth of the stage (a log file). The stage's
// ETA is its own measured rate: wall time so far over the share done. A stage's progress arrives when the work
// reports it (the optimiser after each step, which can take minutes), so a heartbeat thread also writes the line
// when none was written for kHeartbeat seconds, with the time left as estimated at the last report less the time
// since (issue 22 item 18: the demo gave one line in 9.5 minutes of optimisation).
class DemoProgress {
 public:
  static constexpr double kHeartbeat = 30;  // s of wall time

  DemoProgress() : tty_(isatty(2) != 0), ticker_([this] { beat(); }) {}
  ~DemoProgress() {
    {
      std::lock_guard<std::mutex> lock(mu_);
      stop_ = true;
    }
    wake_.notify_all();
    ticker_.join();
  }
  DemoProgress(const DemoProgress&) = delete;
  DemoProgress& operator=(const DemoProgress&) = delete;

  void stage(int k, int count, const std::string& name, const std::string& what) {
    std::lock_guard<std::mutex> lock(mu_);
    end_line();
    k_ = k;
    count_ = count;
    name_ = name;
    start_ = wall_now();
    last_ = -1;
    tenth_ = 0;
    in_stage_ = true;
    have_report_ = false;
    print_line("demo [%d/%d] %s: %s\n", k, count, name.c_str(), what.c_str());
  }
  /// `rest`: estimated wall seconds of the stages after this one (negative: unknown)
  void update(double fraction, const std::string& detail, double rest) {
    std::lock_guard<std::mutex> lock(mu_);
    const double t = wall_now();
    fraction_ = fraction;
    detail_ = detail;
    rest_ = rest;
    report_at_ = t;
    left_at_report_ = fraction > 1e-3 ? (t - start_) * (1 - fraction) / fraction : -1;
    have_report_ = true;
    if (tty_) {
      if (t - last_ < 0.2 && fraction < 1) return;
      show(t);
    } else {
      const int tenth = static_cast<int>(std::floor(fraction * 10));
      if (tenth <= tenth_ || tenth >= 10) return;
      tenth_ = tenth;
      show(t);
    }
  }
  void done(const std::string& what) {
    std::lock_guard<std::mutex> lock(mu_);
    end_line();
    in_stage_ = false;
    print_line("demo [%d/%d] %s: %s\n", k_, count_, name_.c_str(), what.c_str());
  }
  void note(const std::string& what) {
    std::lock_guard<std::mutex> lock(mu_);
    end_line();
    print_line("demo: %s\n", what.c_str());
  }

 private:
  template <class... A>
  void print_line(const char* format, A... args) {
    std::fprintf(stderr, format, args...);
    std::fflush(stderr);
    printed_ = wall_now();
  }
  // the progress line at wall time t (mu_ held)
  void show(double t) {
    const double left = left_at_report_ >= 0 ? std::max(0.0, left_at_report_ - (t - report_at_)) : -1;
    std::string eta = "stage ETA " + clock_text(left);
    if (left >= 0 && rest_ >= 0) eta += ", demo ETA ~" + clock_text(left + rest_);
    if (t - report_at_ >= kHeartbeat) eta += "  (last report " + clock_text(t - report_at_) + " ago)";
    last_ = t;
    if (tty_) {
      print_line("\rdemo [%d/%d] %s %5.1f%%  %s  %s   ", k_, count_, name_.c_str(), 100 * fraction_,
                 detail_.c_str(), eta.c_str());
      live_ = true;
    } else {
      print_line("demo [%d/%d] %s %5.1f%%  %s  %s\n", k_, count_, name_.c_str(), 100 * fraction_,
                 detail_.c_str(), eta.c_str());
    }
  }
  void beat() {
    std::unique_lock<std::mutex> lock(mu_);
    while (!stop_) {
      wake_.wait_for(lock, std::chrono::seconds(1));
      if (stop_) break;
      const double t = wall_now();
      if (in_stage_ && have_report_ && t - printed_ >= kHeartbeat) show(t);
    }
  }
  void end_line() {
    if (live_) std::fprintf(stderr, "\n");
    live_ = false;
  }
  std::mutex mu_;
  std::condition_variable wake_;
  bool stop_ = false;
  bool tty_;
  bool live_ = false;
  bool in_stage_ = false, have_report_ = false;
  int k_ = 0, count_ = 0;
  int tenth_ = 0;
  std::string name_, detail_;
  double start_ = 0, last_ = -1, printed_ = 0;
  double fraction_ = 0, rest_ = -1, report_at_ = 0, left_at_report_ = -1;
  std::thread ticker_;  // last: started once every other member is made
};

int run_demo(const DemoOptions& o) {
  const double wall_start = wall_now();
  // --- everything that can be refused, before anything is simulated or written
  DemoSettings settings;
  settings.scenario = o.flags.build([&](Scenario& sc) {
    const std::pair<const std::string*, const char*> flags[] = {
        {&o.modules, "assembly.modules"}, {&o.time, "assembly.time"}, {&o.seed, "assembly.seed"}};
    for (const auto& [value, key] : flags)
      if (!value->empty()) set_param(sc, key, *value, "command line");
  });
  try {
    settings.budget_seconds = optim::parse_budget(o.budget);
  } catch (const std::invalid_argument& e) {
    throw ConfigError("--budget", 0, o.budget, e.what());
  }
  try {
    settings.budget_stop = optim::parse_budget_stop(o.budget_stop);
  } catch (const std::invalid_argument& e) {
    throw ConfigError("--budget-stop", 0, o.budget_stop, e.what());
  }
  if (o.jobs < 1) throw ConfigError("--jobs", 0, "0", "at least 1 worker process");
  if (o.learn != "offline" && o.learn != "online")
    throw ConfigError("--learn", 0, o.learn, "offline (modloco optimise) or online (modloco learn)");
  settings.online = o.learn == "online";
  const std::string algo = !o.algo.empty() ? o.algo : settings.online ? "random" : "sa";
  try {
    if (settings.online)
      parse_learn_method(algo);
    else
      check_algorithm(algo, 12);
  } catch (const std::invalid_argument& e) {
    throw ConfigError("--algo", 0, algo, e.what());
  }
  if (!(o.window > 0 && o.window <= 600))
    throw ConfigError("--window", 0, std::to_string(o.window), "a time in (0, 600] s");
  settings.window = o.window;
  if (!viewer_available())
    throw std::runtime_error(
        "the viewer was not built (npm was missing when this program was configured): "
        "install npm and rebuild, then run the demo");
  settings.out = o.out;
  settings.algo = algo;
  settings.budget = o.budget;
  settings.jobs = o.jobs;
  settings.resume = o.resume;
  settings.replay_page = [](std::string_view trajectory) { return replay_html(trajectory); };
  DemoProgress progress;
  DemoEvents events;
  events.stage = [&](int k, int count, const std::string& name, const std::string& what) {
    progress.stage(k, count, name, what);
  };
  events.update = [&](double f, const std::string& detail, double rest) { progress.update(f, detail, rest); };
  events.done = [&](const std::string& what) { progress.done(what); };
  events.note = [&](const std::string& what) { progress.note(what); };
  const DemoResult r = run_demo(settings, events);
  const std::filesystem::path out(o.out);
  if (r.status == DemoResult::Status::already_complete) {
    std::printf("demo complete; open %s\n", (out / "replay.html").string().c_str());
    return kExitOk;
  }
  if (r.status == DemoResult::Status::interrupted) return kExitFailed;
  if (!r.stop_reason.empty()) std::printf("demo: %s\n", r.stop_reason.c_str());
  if (r.has_best)
    std::printf("demo: group of %zu modules (%s); %s%s learned a gait covering %.4f m in %.0f s (%s)\n",
                r.group.size(), r.group_text.c_str(), algo.c_str(), settings.online ? " on-line" : "",
                r.best_distance,
                settings.scenario.locomotion.eval_time,
                r.best_accepted ? "passes every honesty check" : ("rejected: " + r.best_reason).c_str());
  std::printf("demo: %.0f s wall in this process; stages %.0f s CPU in all (timing.json)\n",
              wall_now() - wall_start, r.cpu_seconds);
  std::printf("open %s (assembly, then the learned gait); summary in %s\n",
              (out / "replay.html").string().c_str(), (out / "summary.json").string().c_str());
  return r.exploded ? kExitFailed : kExitOk;
}

}  // namespace

void add_demo_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<DemoOptions>();
  auto* cmd = app.add_subcommand(
      "demo", "the main job in one command: assemble, take the largest group, learn a gait, replay both");
  o->flags.add_to(cmd);
  cmd->add_option("--out", o->out, "output folder; rerun the same command into it to continue a killed demo")
      ->required();
  cmd->add_option("--modules", o->modules, "number of modules (assembly.modules, default 25)");
  cmd->add_option("--time", o->time, "simulated seconds of assembly (assembly.time, default 300)");
  cmd->add_option("--seed", o->seed, "seed of the assembly (assembly.seed, default 1) and of the optimiser");
  cmd->add_option("--algo", o->algo,
                  "optimiser (modloco optimise --help lists them; default sa), or with --learn online the "
                  "learning method (spsa or random; default random)");
  cmd->add_option("--learn", o->learn,
                  "how the gait is learned: offline (modloco optimise, a fresh group per trial) or online "
                  "(modloco learn, the group never reset; docs/learning.md)")
      ->type_name("MODE")
      ->capture_default_str();
  cmd->add_option("--window", o->window, "--learn online: each parameter set is measured over this time (s)")
      ->capture_default_str();
  cmd->add_option("--budget", o->budget,
                  "simulated time the optimiser (or the on-line learning, its finer-step re-runs counted) may "
                  "spend: 600s, 20m, 1h")
      ->capture_default_str();
  cmd->add_option("--budget-stop", o->budget_stop,
                  "off-line: exact stops the optimiser at the budget, inside a step if need be; step finishes the "
                  "step (as before 2026-12-22)")
      ->type_name("RULE")
      ->capture_default_str();
  cmd->add_option("--jobs", o->jobs, "worker processes evaluating gaits (results do not depend on it)")
      ->capture_default_str();
  cmd->add_flag("--resume", o->resume, "only continue: refuse a folder that holds no demo");
  cmd->callback([&action, o] { action = [o] { return run_demo(*o); }; });
}

}  // namespace modloco::cli
