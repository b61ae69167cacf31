// modloco gaits: the quadruped gait transitions of the seed's §3.5; writes transitions.json, CSV series,
// plots.
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "modloco/config.hpp"
#include "modloco/experiments.hpp"

namespace modloco::cli {

namespace {

using namespace modloco::cpg;

struct GaitsOptions {
  ScenarioFlags flags;
  std::string out;
  // kept as text and set through the parameter table, so range errors name the key
  std::string trials, seed, momentum, link_type, interval, improved_gain, improved_control, amplitude_gain,
      amplitude_control;
  bool no_epoch = false;
  bool no_plot = false;
  unsigned threads = 0;
};

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

// 20 visible characters ("±" is two bytes, so printf widths cannot pad it)
std::string cell(const TransitionStats& st) {
  char b[64];
  if (st.converged == 0)
    std::snprintf(b, sizeof b, "none        %3d/%-3d", st.converged, st.trials);
  else
    std::snprintf(b, sizeof b, "%5.2f ± %4.2f %3d/%-3d", st.mean_s, st.sd_s, st.converged, st.trials);
  return b;
}

void print_table(const VariantResult& v) {
  std::printf("  %-7s", "from\\to");
  for (int to = 0; to < kGaitCount; ++to) std::printf(" | %-26s", gait_name(to));
  std::printf("\n");
  for (int from = 0; from < kGaitCount; ++from) {
    std::printf("  %-7s", gait_name(from));
    for (int to = 0; to < kGaitCount; ++to) {
      if (from == to) {
        std::printf(" | %-26s", "-");
        continue;
      }
      const auto& st = v.stats[static_cast<std::size_t>(from)][static_cast<std::size_t>(to)];
      std::printf(" | %s [%.1f]", cell(st).c_str(),
                  seed_table()[static_cast<std::size_t>(from)][static_cast<std::size_t>(to)]);
    }
    std::printf("\n");
  }
}

void print_drift(const VariantResult& v, double nominal) {
  for (const DriftResult& d : v.drift) {
    if (!d.reached || d.diverged) {
      std::printf("    %-5s  %s\n", gait_name(d.gait), d.reached ? "diverged" : "not reached");
      continue;
    }
    std::printf(
        "    %-5s  amplitude %5.2f -> %5.2f deg (nominal %.1f, %+.2f)   max |weight| %6.3f -> %6.3f rad, "
        "slope %.4f rad/s   phase error %.3f cycles\n",
        gait_name(d.gait), d.amplitude_deg_start, d.amplitude_deg_end, nominal, d.amplitude_deg_end - nominal,
        d.weight_max_start, d.weight_max_end, d.weight_slope_max, d.phase_error_end);
  }
}

int run(const GaitsOptions& o) {
  GaitsSettings settings;
  settings.scenario = o.flags.build([&](Scenario& sc) {
    const std::pair<const std::string*, const char*> flags[] = {
        {&o.trials, "gaits.trials"},
        {&o.seed, "gaits.seed"},
        {&o.momentum, "cpg.momentum"},
        {&o.link_type, "cpg.link_type"},
        {&o.interval, "cpg.interval"},
        {&o.improved_gain, "gaits.improved_gain"},
        {&o.improved_control, "gaits.improved_control"},
        {&o.amplitude_gain, "cpg.amplitude_gain"},
        {&o.amplitude_control, "cpg.amplitude_control"}};
    for (const auto& [value, key] : flags)
      if (!value->empty()) set_param(sc, key, *value, "command line");
    if (o.no_epoch) sc.cpg.epoch_updating = false;
  });
  settings.out = o.out;
  settings.threads = o.threads;
  settings.plot = !o.no_plot;
  Progress progress("gaits");
  const GaitsExperiment e = gaits_experiment(settings, [&](double f) { progress.update(f); });
  progress.done();
  if (!e.plotted) std::cerr << "modloco: note: gnuplot failed; the .gp scripts are left in " << o.out << "\n";
  const Scenario& s = settings.scenario;
  const GaitsResult& r = e.result;
  const double wall = e.wall_seconds;

  const GaitsParams& g = s.gaits;
  std::printf(
      "quadruped gait transitions (seed §3.5): %d trials per transition, seed %llu, link type %s, "
      "eta %g, mu %g, epoch %s, error sampled every %g s\n",
      g.trials, static_cast<unsigned long long>(g.seed), s.cpg.link_type.c_str(), s.cpg.eta, s.cpg.momentum,
      s.cpg.epoch_updating ? fmt("%g s", s.cpg.epoch).c_str() : "off", s.cpg.interval);
  std::printf(
      "converged = every phase difference within %g cycles of its target, held for %g s, within %g s of "
      "the switch\n\n",
      g.tolerance, g.hold, g.max_time);
  for (const VariantResult& v : r.variants) {
    std::string what = v.name == "seed" ? "seed's algorithm" : "improved";
    if (v.alg.amplitude_control > 0) what += fmt(", amplitude regulation %g/s", v.alg.amplitude_control);
    if (v.alg.amplitude_gain > 0) what += fmt(", amplitude term in the error %g", v.alg.amplitude_gain);
    std::printf("%s: mean ± sd (s) over converged trials, converged/trials, [seed Table 3.1(b)]\n",
                what.c_str());
    print_table(v);
    std::printf("  drift over %g s after convergence:\n", g.drift_time);
    print_drift(v, g.amplitude_deg);
    std::printf("\n");
  }
  std::printf("wall time %.1f s; wrote %s/transitions.json, demo_*.csv, drift.csv%s\n", wall, o.out.c_str(),
              o.no_plot ? "" : " and the fig3_*.png plots");
  return kExitOk;
}

}  // namespace

void add_gaits_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<GaitsOptions>();
  auto* cmd = app.add_subcommand(
      "gaits", "quadruped gait transitions with adaptive oscillators (seed §3.5, Table 3.1)");
  o->flags.add_to(cmd);
  cmd->add_option("--out", o->out, "output folder")->required();
  cmd->add_option("--trials", o->trials, "trials per ordered transition (gaits.trials)");
  cmd->add_option("--seed", o->seed, "experiment seed (gaits.seed)");
  cmd->add_option("--threads", o->threads, "worker threads, 0 = all cores (results do not depend on it)");
  cmd->add_option("--momentum", o->momentum, "momentum mu, 0 switches it off (cpg.momentum)");
  cmd->add_option("--link-type", o->link_type, "a forward, b recurrent, c tied recurrent (cpg.link_type)");
  cmd->add_option("--interval", o->interval, "time between error samples in s (cpg.interval)");
  cmd->add_flag("--no-epoch", o->no_epoch,
                "update the weights at every error sample (cpg.epoch_updating=false)");
  cmd->add_option("--amplitude-gain", o->amplitude_gain,
                  "amplitude term of the main run (cpg.amplitude_gain)");
  cmd->add_option("--amplitude-control", o->amplitude_control,
                  "amplitude regulation rate of the main run in 1/s (cpg.amplitude_control)");
  cmd->add_option("--improved-control", o->improved_control,
                  "amplitude regulation of the improved variant in 1/s (gaits.improved_control)");
  cmd->add_option("--improved-gain", o->improved_gain,
                  "amplitude term of the improved variant; both 0 = no improved run (gaits.improved_gain)");
  cmd->add_flag("--no-plot", o->no_plot, "skip the gnuplot figures");
  cmd->callback([&action, o] { action = [o] { return run(*o); }; });
}

}  // namespace modloco::cli
