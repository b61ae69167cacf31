// The quadruped gait transitions as an experiment: run them, write the series and the figures of the seed's
// Figs 3.2-3.5 and the drift after convergence.
#include <chrono>
#include <cmath>
#include <cstdio>

#include "modloco/experiments.hpp"
#include "modloco/files.hpp"
#include "modloco/plot.hpp"

namespace modloco {

namespace {

using namespace modloco::cpg;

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

}  // namespace

GaitsExperiment gaits_experiment(const GaitsSettings& settings, const std::function<void(double)>& progress) {
  const Scenario& s = settings.scenario;
  validate_gaits(s);
  prepare_output_dir(settings.out);
  const std::filesystem::path& out = settings.out;
  GaitsExperiment e;
  const auto t0 = std::chrono::steady_clock::now();
  e.result = run_gaits(s, settings.threads, progress);
  e.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const GaitsResult& r = e.result;

  write_file_atomic(out / "transitions.json", gaits_json(s, r));
  for (const DemoRun& d : r.demos) write_file_atomic(out / demo_file(d), demo_csv(d));
  write_file_atomic(out / "drift.csv", drift_csv(r));
  if (settings.plot) {
    bool ok = plot_with_gnuplot(out, "fig3_2_transitions", transitions_script(r, s), 1200, 1100);
    const char* names[] = {"fig3_3_bound_trot", "fig3_4_walk_bound", "fig3_5_trot_walk"};
    for (std::size_t k = 0; k < r.demos.size() && k < 3; ++k)
      if (r.demos[k].reached) ok = plot_with_gnuplot(out, names[k], weights_script(r.demos[k]), 1100, 900) && ok;
    e.plotted = plot_with_gnuplot(out, "drift", drift_script(r), 1000, 800) && ok;
  }
  return e;
}

}  // namespace modloco
