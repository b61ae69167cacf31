// modloco learn: on-line learning of a gait while the group keeps moving (issue 18, docs/learning.md).
#include <algorithm>
#include <csignal>
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "modloco/config.hpp"
#include "modloco/files.hpp"
#include "modloco/learn.hpp"
#include "modloco/optim/driver.hpp"
#include "modloco/optim/gait_problem.hpp"

namespace modloco::cli {

namespace {

volatile std::sig_atomic_t g_stop = 0;
void on_learn_stop(int) { g_stop = 1; }  // stop at the next window boundary, with its checkpoint

struct LearnOptions {
  ScenarioFlags flags;
  std::string group, method = "spsa", time = "30m", out, perturb, perturb_at, verify = to_string(LearnSettings{}.verify);
  LearnSettings settings;
  bool resume = false;
};

int run_learn(LearnOptions& o) {
  const Scenario s = o.flags.build();
  try {
    o.settings.method = parse_learn_method(o.method);
  } catch (const std::invalid_argument& e) {
    throw ConfigError("--method", 0, o.method, e.what());
  }
  try {
    o.settings.verify = parse_learn_verify(o.verify);
  } catch (const std::invalid_argument& e) {
    throw ConfigError("--verify", 0, o.verify, e.what());
  }
  double budget = 0;
  try {
    budget = optim::parse_budget(o.time);
  } catch (const std::invalid_argument& e) {
    throw ConfigError("--time", 0, o.time, e.what());
  }
  if (o.perturb.empty() && !o.perturb_at.empty())
    throw ConfigError("--perturb-at", 0, o.perturb_at, "needs --perturb (what to change)");
  if (!o.perturb.empty()) {
    try {
      o.settings.perturb = parse_perturbation(o.perturb);
    } catch (const std::invalid_argument& e) {
      throw ConfigError("--perturb", 0, o.perturb, e.what());
    }
  }
  if (!o.perturb_at.empty()) {
    try {
      o.settings.perturb_at = optim::parse_budget(o.perturb_at);
    } catch (const std::invalid_argument& e) {
      throw ConfigError("--perturb-at", 0, o.perturb_at, e.what());
    }
  }
  if (const std::string why = o.settings.problem(); !why.empty()) {
    std::string flag = "--" + why.substr(0, why.find(':'));
    std::replace(flag.begin(), flag.end(), '_', '-');
    throw ConfigError(flag, 0, "", why.substr(why.find(':') + 2));
  }
  const std::string group_file = find_input(o.group, "--group", "groups", ".json");  // a shipped group by name too
  const WorldState group = optim::load_gait_group(group_file, s);
  const Perturbation& p = o.settings.perturb;
  if ((p.kind == Perturbation::Kind::freeze || p.kind == Perturbation::Kind::heavy) &&
      p.module >= static_cast<int>(group.modules.size()))
    throw ConfigError("--perturb", 0, o.perturb,
                      "module " + std::to_string(p.module) + " is not in the group (modules 0.." +
                          std::to_string(group.modules.size() - 1) + ")");
  if (p.kind == Perturbation::Kind::rough && s.world.model != "reference")
    throw ConfigError("--perturb", 0, o.perturb, "rough ground needs world.model = \"reference\"");
  std::signal(SIGINT, on_learn_stop);
  std::signal(SIGTERM, on_learn_stop);
  Progress progress("learn");
  const LearnResult r =
      run_learning(s, group, group_file, o.settings, budget, o.out, o.resume, [&](const LearnStep& step) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "%s  best %.3f m", optim::format_duration(step.time).c_str(), step.best);
        progress.update(std::min(1.0, step.time / budget), buf);
        return g_stop == 0;
      });
  progress.done();
  std::printf("%s on %zu modules: best window %.4f m / %g s after %llu windows, %s simulated%s%s\n",
              to_string(o.settings.method), group.modules.size(), r.best, o.settings.reward_time,
              static_cast<unsigned long long>(r.windows), optim::format_duration(r.time).c_str(),
              r.finished ? "" : " [interrupted: --resume continues]", r.resumed ? " (resumed)" : "");
  std::printf("wrote %s/log.csv, best.json, final.json, progress.png, checkpoint%s\n", o.out.c_str(),
              o.settings.record ? ", trajectory.mlt (modloco view makes its replay.html)" : "");
  return r.finished ? kExitOk : kExitFailed;
}

}  // namespace

void add_learn_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<LearnOptions>();
  auto* cmd = app.add_subcommand("learn", "learn a gait on-line while the group keeps moving (docs/learning.md)");
  o->flags.add_to(cmd);
  LearnSettings& ls = o->settings;
  cmd->add_option("--group", o->group,
                  "group file (modloco group) or any world file (its largest group), or a shipped group by name")
      ->required();
  cmd->add_option("--method", o->method, "spsa or random (the seed's §4.2)")->capture_default_str();
  cmd->add_option("--time", o->time, "simulated learning time: 600s, 30m, 2h")
      ->capture_default_str()
      ->type_name("DURATION");
  cmd->add_option("--seed", ls.seed, "seed of every random stream")->capture_default_str();
  cmd->add_option("--window", ls.window, "each parameter set is measured over this time after its blend (s)")
      ->capture_default_str();
  cmd->add_option("--sigma", ls.sigma, "random: a gene's step, share of its range")->capture_default_str();
  cmd->add_option("--gain", ls.gain, "spsa: gene step per unit of estimated gradient")->capture_default_str();
  cmd->add_option("--perturbation", ls.perturbation, "spsa: probe size, share of a gene's range")
      ->capture_default_str();
  cmd->add_option("--max-step", ls.max_step, "spsa: largest step of a gene per iteration")->capture_default_str();
  cmd->add_option("--window-step-checks", ls.window_step_checks,
                  "finer-step re-runs of every window (h/2, h/4, ...); a new best gets locomotion.step_checks")
      ->capture_default_str();
  cmd->add_option("--remeasure", ls.remeasure,
                  "random: every N-th window runs the best point again and its reward becomes the mean of its "
                  "windows (0: never)")
      ->capture_default_str()
      ->type_name("N");
  cmd->add_option("--restart", ls.restart,
                  "random: after N windows without a new best point, start again from a fresh random point (0: never)")
      ->capture_default_str()
      ->type_name("N");
  cmd->add_option("--start-amplitude", ls.start_amplitude,
                  "the start point (and each restart's) draws every amplitude gene in [X, 1] instead of [0, 1]")
      ->capture_default_str()
      ->type_name("X");
  cmd->add_option("--perturb", o->perturb,
                  "change the world once --perturb-at is reached: freeze:M, slope[:DEG], rough[:H], heavy:M[:F] "
                  "(docs/learning.md)")
      ->type_name("KIND[:ARGS]");
  cmd->add_option("--perturb-at", o->perturb_at,
                  "simulated learning time after which the world is changed: 600s, 15m (default: at once)")
      ->type_name("DURATION");
  cmd->add_flag("--budget-counts-checks", ls.budget_counts_checks,
               "--time counts the finer-step re-runs too, as modloco optimise's --budget does");
  cmd->add_option("--verify", o->verify,
                  "a candidate best is scored again from rest as modloco evaluate scores it: off; best (only one that "
                  "passes becomes best.json); learner (and one that fails earns the learner 0)")
      ->capture_default_str()
      ->type_name("MODE");
  cmd->add_flag("--record", ls.record,
                "record the first window, about 8 more over the run and the best one into trajectory.mlt, with "
                "every window's speed (modloco view DIR)");
  cmd->add_option("--out", o->out, "output folder")->required();
  cmd->add_flag("--resume", o->resume, "continue from the folder's checkpoint");
  cmd->callback([&action, o] { action = [o] { return run_learn(*o); }; });
}

}  // namespace modloco::cli
