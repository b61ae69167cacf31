// modloco gaits: the quadruped gait transitions of the seed's §3.5; writes transitions.json, CSV series,
// plots.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "commands.hpp"
#include "modloco/config.hpp"
#include "modloco/cpg/gaits.hpp"
#include "modloco/files.hpp"
#include "modloco/plot.hpp"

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

// the six transitions of Fig 3.2, each cut from the demo that contains it
struct Window {
  const DemoRun* demo;
  int from, to;
  double switch_s, time_s;
};

std::vector<Window> transition_windows(const GaitsResult& r) {
  std::vector<Window> w;
  for (int from = 0; from < kGaitCount; ++from)
    for (int to = 0; to < kGaitCount; ++to) {
      if (from == to) continue;
      for (const DemoRun& d : r.demos) {
        if (!d.reached) continue;
        if (d.first == from && d.second == to) w.push_back({&d, from, to, d.switch1_s, d.time1_s});
        if (d.second == from && d.first == to) w.push_back({&d, from, to, d.switch2_s, d.time2_s});
      }
    }
  return w;
}

std::string demo_file(const DemoRun& d) {
  return std::string("demo_") + gait_name(d.first) + "-" + gait_name(d.second) + ".csv";
}

// Fig 3.2: the four oscillators around each transition, LF on top
std::string transitions_script(const GaitsResult& r, const Scenario& s) {
  const double a = s.gaits.amplitude_deg;
  std::string g =
      "set datafile separator ','\nset multiplot layout 3,2 title 'Four oscillators at each gait "
      "transition (LF, LH, RH, RF from top; seed Fig 3.2)'\nset xlabel 'time since switch (s)'\n"
      "set ytics ('LF' " +
      fmt("%g", 9 * a) + ", 'LH' " + fmt("%g", 6 * a) + ", 'RH' " + fmt("%g", 3 * a) +
      ", 'RF' 0)\nset key off\n";
  for (const Window& w : transition_windows(r)) {
    const std::string sw = fmt("%.6f", w.switch_s);
    g += "unset arrow\nset arrow from 0, graph 0 to 0, graph 1 nohead dt 2\n";
    if (w.time_s >= 0)
      g += "set arrow from " + fmt("%.3f", w.time_s) + ", graph 0 to " + fmt("%.3f", w.time_s) +
           ", graph 1 nohead lc rgb 'dark-green'\n";
    g += std::string("set title '") + gait_name(w.from) + " -> " + gait_name(w.to) +
         (w.time_s >= 0 ? "  (converged after " + fmt("%.2f", w.time_s) + " s)" : "  (not converged)") +
         "'\n";
    g += "set xrange [-2:" + fmt("%g", std::min(s.gaits.demo_segment, 10.0)) + "]\nset yrange [" +
         fmt("%g", -2.2 * a) + ":" + fmt("%g", 11.2 * a) + "]\n";
    // LF, LH, RH, RF (columns 2-5) stacked from the top
    g += "plot '" + demo_file(*w.demo) + "'";
    for (int leg = 0; leg < 4; ++leg) {
      if (leg) g += ", ''";
      g.append(" skip 1 using ($1-").append(sw).append("):($").append(std::to_string(2 + leg)).append("+");
      g.append(fmt("%g", (9 - 3 * leg) * a)).append(") with lines lw 1.2");
    }
    g += "\n";
  }
  return g + "unset multiplot\n";
}

// Figs 3.3-3.5: phase differences and the weights a_ij, b_ij through first -> second -> first
std::string weights_script(const DemoRun& d) {
  const std::string f = demo_file(d);
  std::string g = "set datafile separator ','\nset multiplot layout 3,1 title '" +
                  std::string(gait_name(d.first)) + " -> " + gait_name(d.second) + " -> " +
                  gait_name(d.first) +
                  ": phase differences and coupling weights (seed Figs 3.3-3.5)'\n"
                  "set key outside right\nset xlabel 'time (s)'\n";
  g += "set arrow from " + fmt("%.6f", d.switch1_s) + ", graph 0 to " + fmt("%.6f", d.switch1_s) +
       ", graph 1 nohead dt 2\nset arrow from " + fmt("%.6f", d.switch2_s) + ", graph 0 to " +
       fmt("%.6f", d.switch2_s) + ", graph 1 nohead dt 2\n";
  g += "set ylabel 'phase difference (cycles)'\nplot '" + f +
       "' skip 1 using 1:10 with lines title 'phi12', '' skip 1 using 1:11 with lines title 'phi43', "
       "'' skip 1 using 1:12 with lines title 'phi14', '' skip 1 using 1:13 with lines title 'phi23', "
       "'' skip 1 using 1:14 with lines dt 3 lc rgb 'gray40' title 'targets', '' skip 1 using 1:15 with "
       "lines dt 3 "
       "lc rgb 'gray40' notitle, '' skip 1 using 1:16 with lines dt 3 lc rgb 'gray40' notitle, '' skip 1 "
       "using 1:17 "
       "with lines dt 3 lc rgb 'gray40' notitle\n";
  g += "set ylabel 'a_ij (rad)'\nplot '" + f +
       "' skip 1 using 1:18 with lines title 'a12', '' skip 1 using 1:22 with lines title 'a43', '' skip 1 "
       "using "
       "1:26 with lines title 'a14', '' skip 1 using 1:30 with lines title 'a23'\n";
  g += "set ylabel 'b_ij (rad)'\nplot '" + f +
       "' skip 1 using 1:19 with lines title 'b12', '' skip 1 using 1:23 with lines title 'b43', '' skip 1 "
       "using "
       "1:27 with lines title 'b14', '' skip 1 using 1:31 with lines title 'b23'\n";
  return g + "unset multiplot\n";
}

std::string drift_script(const GaitsResult& r) {
  std::string g =
      "set datafile separator ','\nset multiplot layout 2,1 title 'Drift after convergence in each "
      "gait'\nset key outside right\nset xlabel 'time since the gait was reached (s)'\n";
  std::string amp = "set ylabel 'mean amplitude (deg)'\nplot ",
              wts = "set ylabel 'largest |weight| (rad)'\nplot ";
  int col = 2;
  bool first = true;
  for (const VariantResult& v : r.variants)
    for (const DriftResult& d : v.drift) {
      const std::string name = v.name + " " + gait_name(d.gait);
      const std::string style = v.name == "seed" ? "" : " dt 2";
      for (auto [text, c] : {std::pair<std::string*, int>{&amp, col}, {&wts, col + 1}}) {
        text->append(first ? "'drift.csv'" : ", ''").append(" skip 1 using 1:").append(std::to_string(c));
        text->append(" with lines").append(style).append(" title '").append(name).append("'");
      }
      col += 2;
      first = false;
    }
  return g + amp + "\n" + wts + "\nunset multiplot\n";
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
  const Scenario s = o.flags.build([&](Scenario& sc) {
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
  validate_gaits(s);
  prepare_output_dir(o.out);
  const std::filesystem::path out(o.out);
  Progress progress("gaits");
  const auto t0 = std::chrono::steady_clock::now();
  const GaitsResult r = run_gaits(s, o.threads, [&](double f) { progress.update(f); });
  progress.done();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  write_file_atomic(out / "transitions.json", gaits_json(s, r));
  for (const DemoRun& d : r.demos) write_file_atomic(out / demo_file(d), demo_csv(d));
  write_file_atomic(out / "drift.csv", drift_csv(r));
  bool plots_ok = true;
  if (!o.no_plot) {
    plots_ok = plot_with_gnuplot(out, "fig3_2_transitions", transitions_script(r, s), 1200, 1100) && plots_ok;
    const char* names[] = {"fig3_3_bound_trot", "fig3_4_walk_bound", "fig3_5_trot_walk"};
    for (std::size_t k = 0; k < r.demos.size() && k < 3; ++k)
      if (r.demos[k].reached)
        plots_ok = plot_with_gnuplot(out, names[k], weights_script(r.demos[k]), 1100, 900) && plots_ok;
    plots_ok = plot_with_gnuplot(out, "drift", drift_script(r), 1000, 800) && plots_ok;
    if (!plots_ok)
      std::cerr << "modloco: note: gnuplot failed; the .gp scripts are left in " << o.out << "\n";
  }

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
