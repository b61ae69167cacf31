// aggregate.csv and the Fig 2.1/2.2-style figures, computed in run-index order so the bytes never depend on
// which worker finished first.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <sstream>

#include "modloco/csv.hpp"
#include "modloco/plot.hpp"
#include "modloco/sweep.hpp"
#include "sweep/commands.hpp"

namespace modloco {

namespace {

std::string num(double v) {
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, end);
}

struct Stat {
  std::size_t n = 0;
  double mean = 0, sd = 0;  // sd: sample standard deviation, nan below two values
};

Stat stat_of(const std::vector<double>& xs) {
  Stat s;
  s.n = xs.size();
  if (xs.empty()) return s;
  double sum = 0;
  for (double x : xs) sum += x;
  s.mean = sum / static_cast<double>(xs.size());
  if (xs.size() < 2) {
    s.sd = std::nan("");
    return s;
  }
  double ss = 0;
  for (double x : xs) ss += (x - s.mean) * (x - s.mean);
  s.sd = std::sqrt(ss / static_cast<double>(xs.size() - 1));
  return s;
}

struct SettingStats {
  std::size_t runs = 0, exploded = 0;
  std::vector<Stat> metrics;  // sweep_metric_names order, over runs that did not explode
};

std::vector<SettingStats> per_setting(const SweepDesign& d, std::vector<const SweepRecord*> records) {
  std::sort(records.begin(), records.end(),
            [](const SweepRecord* a, const SweepRecord* b) { return a->run < b->run; });
  const auto& names = sweep_metric_names(d.command);
  std::vector<std::vector<std::vector<double>>> values(d.settings(),
                                                       std::vector<std::vector<double>>(names.size()));
  std::vector<SettingStats> out(d.settings());
  for (const SweepRecord* r : records) {
    const std::size_t st = static_cast<std::size_t>(r->run / static_cast<std::uint64_t>(d.repetitions));
    ++out[st].runs;
    if (r->exploded) {
      ++out[st].exploded;
      continue;
    }
    for (std::size_t m = 0; m < names.size(); ++m)
      if (!std::isnan(r->values[m].second)) values[st][m].push_back(r->values[m].second);  // NaN: the run lacks it
  }
  for (std::size_t st = 0; st < d.settings(); ++st)
    for (const auto& v : values[st]) out[st].metrics.push_back(stat_of(v));
  return out;
}

std::string file_safe(const std::string& s) {
  std::string o;
  for (char c : s)
    o += (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '-' || c == '_') ? c : '-';
  return o;
}

std::string short_key(const std::string& key) {
  return key.substr(key.rfind('.') + 1);
}

std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("''") : std::string(1, c);
  return q + "'";
}

std::size_t axis_index(const SweepDesign& d, const std::string& key) {
  for (std::size_t a = 0; a < d.axes.size(); ++a)
    if (d.axes[a].key == key) return a;
  return d.axes.size();
}

bool numeric(const std::string& t, double* v) {
  const char* end = t.data() + t.size();
  auto [p, ec] = std::from_chars(t.data(), end, *v);
  return ec == std::errc() && p == end;
}

}  // namespace

std::string sweep_aggregate_csv(const SweepDesign& d, std::vector<const SweepRecord*> records) {
  const auto stats = per_setting(d, std::move(records));
  const auto& names = sweep_metric_names(d.command);
  const auto& spec = detail::sweep_command_spec(d.command);
  std::vector<std::string> header = {"setting"};
  for (const auto& a : d.axes) header.push_back(a.key);
  header.push_back("runs");
  if (!spec.flag.empty()) header.push_back(spec.flag);
  for (const auto& m : names) {
    header.push_back(m + "_mean");
    header.push_back(m + "_sd");
    if (spec.counts) header.push_back(m + "_n");
  }
  // a swept value is any text (a string parameter, a file name): csv_row quotes what needs it
  std::string o = csv_row(header);
  for (std::size_t st = 0; st < d.settings(); ++st) {
    std::vector<std::string> row = {std::to_string(st)};
    const auto c = d.coordinates(st);
    for (std::size_t a = 0; a < d.axes.size(); ++a) row.push_back(d.axes[a].values[c[a]]);
    row.push_back(std::to_string(stats[st].runs));
    if (!spec.flag.empty()) row.push_back(std::to_string(stats[st].exploded));
    for (const Stat& s : stats[st].metrics) {
      row.push_back(s.n > 0 ? num(s.mean) : "");
      row.push_back(s.n > 1 ? num(s.sd) : "");
      if (spec.counts) row.push_back(std::to_string(s.n));
    }
    o += csv_row(row);
  }
  return o;
}

std::vector<std::string> write_sweep_plots(const SweepDesign& d, std::vector<const SweepRecord*> records,
                                           const std::filesystem::path& dir, bool* gnuplot_ok) {
  if (gnuplot_ok) *gnuplot_ok = true;
  std::vector<std::string> written;
  const std::size_t xa = axis_index(d, d.plot.x);
  if (xa == d.axes.size()) return written;
  std::vector<double> xs;
  for (const auto& v : d.axes[xa].values) {
    double x = 0;
    if (!numeric(v, &x)) return written;
    xs.push_back(x);
  }
  std::vector<std::size_t> x_order(xs.size());
  for (std::size_t i = 0; i < xs.size(); ++i) x_order[i] = i;
  std::sort(x_order.begin(), x_order.end(), [&](std::size_t a, std::size_t b) { return xs[a] < xs[b]; });
  const std::size_t ca = axis_index(d, d.plot.curves);
  const std::size_t n_curves = ca < d.axes.size() ? d.axes[ca].values.size() : 1;
  std::vector<std::size_t> fa;
  for (const auto& k : d.plot.figures) fa.push_back(axis_index(d, k));

  const auto stats = per_setting(d, std::move(records));
  const auto& names = sweep_metric_names(d.command);
  // the three panels: which metric (index into names) and its axis label
  std::vector<std::size_t> panel;
  std::vector<std::string> labels;
  for (const auto& [metric, label] : detail::sweep_command_spec(d.command).panels) {
    panel.push_back(static_cast<std::size_t>(std::find(names.begin(), names.end(), metric) - names.begin()));
    labels.push_back(label);
  }

  // settings grouped by the values of the figure axes, in setting order
  std::map<std::vector<std::size_t>, std::vector<std::size_t>> figures;
  for (std::size_t st = 0; st < d.settings(); ++st) {
    const auto c = d.coordinates(st);
    std::vector<std::size_t> key;
    key.reserve(fa.size());
    for (std::size_t a : fa) key.push_back(c[a]);
    figures[key].push_back(st);
  }
  for (const auto& [fig_coord, settings] : figures) {
    std::string name = "fig", title;
    for (std::size_t i = 0; i < fa.size(); ++i) {
      const SweepAxis& ax = d.axes[fa[i]];
      name += "_" + file_safe(short_key(ax.key)) + "_" + file_safe(ax.values[fig_coord[i]]);
      title += (i ? ", " : "") + ax.key + " = " + ax.values[fig_coord[i]];
    }
    if (title.empty()) title = d.source;
    // cell[curve][x] = setting
    std::vector<std::vector<std::size_t>> cell(n_curves, std::vector<std::size_t>(xs.size(), d.settings()));
    for (std::size_t st : settings) {
      const auto c = d.coordinates(st);
      cell[ca < d.axes.size() ? c[ca] : 0][c[xa]] = st;
    }
    std::ostringstream dat;
    dat << "# " << title << "\n# " << d.plot.x;
    for (std::size_t m = 0; m < labels.size(); ++m)
      dat << " " << names[panel[m]] << "_mean " << names[panel[m]] << "_sem";
    dat << " n\n";
    std::vector<std::size_t> curves_with_points;
    for (std::size_t cv = 0; cv < n_curves; ++cv) {
      std::ostringstream block;
      std::size_t points = 0;
      for (std::size_t xi : x_order) {
        const std::size_t st = cell[cv][xi];
        if (st >= d.settings()) continue;
        bool any = false;
        for (std::size_t m : panel) any = any || stats[st].metrics[m].n > 0;
        if (!any) continue;
        ++points;
        block << d.axes[xa].values[xi];
        for (std::size_t m : panel) {
          const Stat& s = stats[st].metrics[m];
          if (s.n == 0) {
            block << " NaN NaN";  // gnuplot leaves the point out
            continue;
          }
          block << " " << num(s.mean) << " "
                << num(s.n > 1 ? s.sd / std::sqrt(static_cast<double>(s.n)) : 0.0);
        }
        block << " " << stats[st].runs - stats[st].exploded << "\n";
      }
      if (points == 0) continue;
      // gnuplot's `index` counts blocks separated by two blank lines
      if (!curves_with_points.empty()) dat << "\n\n";
      dat << "# " << (ca < d.axes.size() ? d.axes[ca].key + " = " + d.axes[ca].values[cv] : d.plot.x) << "\n"
          << block.str();
      curves_with_points.push_back(cv);
    }
    if (curves_with_points.empty()) continue;
    write_file_atomic(dir / (name + ".dat"), dat.str());
    // One key for the three panels, in a column right of the last one, titled with the curves' parameter: a key
    // below each panel put its title over the x label. Fixed margins keep the three panels the same size, and the
    // right margin is as wide as the key's longest line (about 7 px a character at Sans 10, plus the sample).
    const bool keyed = ca < d.axes.size();
    std::size_t key_chars = keyed ? d.axes[ca].key.size() : 0;
    for (std::size_t cv : curves_with_points)
      if (keyed) key_chars = std::max(key_chars, d.axes[ca].values[cv].size() + 6);
    const double key_right =
        keyed ? std::round(1000 * std::clamp(1 - (7.0 * static_cast<double>(key_chars) + 30) / 1500, 0.6, 0.93)) / 1000
              : 0.98;
    std::ostringstream gp;
    gp << "set multiplot layout 1,3 margins 0.045," << num(key_right) << ",0.1,0.9 spacing 0.055,0 title "
       << quoted(title + "  (mean and standard error over runs)") << "\n"
       << "set xlabel " << quoted(d.plot.x)
       << "\nunset key\nset grid\nset offsets graph 0.05, graph 0.05, graph 0.05, graph 0.05\n";
    for (std::size_t m = 0; m < labels.size(); ++m) {
      if (keyed && m + 1 == labels.size())
        gp << "set key at screen " << num(key_right + 0.01) << ", graph 1 left top vertical Left reverse title "
           << quoted(d.axes[ca].key) << "\n";
      gp << "set ylabel " << quoted(labels[m]) << "\nplot ";
      for (std::size_t i = 0; i < curves_with_points.size(); ++i) {
        const std::size_t cv = curves_with_points[i];
        const std::string curve_title = ca < d.axes.size() ? d.axes[ca].values[cv] : "";
        gp << (i ? ", " : "") << (i ? "''" : quoted(name + ".dat")) << " index " << i
           << " using 1:" << 2 + 2 * m << ":" << 3 + 2 * m << " with yerrorlines "
           << (curve_title.empty() ? "notitle" : "title " + quoted(curve_title));
      }
      gp << "\n";
    }
    const bool ok = plot_with_gnuplot(dir, name, gp.str(), 1500, 560);
    if (!ok && gnuplot_ok) *gnuplot_ok = false;
    written.push_back(name);
  }
  return written;
}

}  // namespace modloco
