// The quadruped gait-transition experiment of the seed's §3.5 (Table 3.1(b), Figs 3.2-3.5).
#include "modloco/cpg/gaits.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "modloco/config.hpp"
#include "modloco/csv.hpp"
#include "modloco/rng.hpp"
#include "modloco/version.hpp"

namespace modloco::cpg {

namespace {

constexpr double kDeg = kPi / 180;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double max_amplitude_deg(const Network& n) {
  double a = 0;
  for (std::size_t i = 0; i < n.size(); ++i) a = std::max(a, n.amplitude(i));
  return a / kDeg;
}

double mean_amplitude_deg(const Network& n) {
  double a = 0;
  for (std::size_t i = 0; i < n.size(); ++i) a += n.amplitude(i);
  return a / static_cast<double>(n.size()) / kDeg;
}

void set_gait(Network& n, const std::array<double, 4>& targets) {
  for (std::size_t k = 0; k < 4; ++k) n.set_target(k, targets[k]);
}

std::uint64_t steps_for(double seconds, double step) {
  return static_cast<std::uint64_t>(std::llround(std::max(0.0, seconds) / step));
}

// a random start that reached its gait
struct Started {
  std::optional<Network> net;
  int attempts = 0;
  bool diverged = false;
  double entered = 0;  // start of the held window (s)
};

// fresh random phases until the gait is reached and held, at most gaits.start_attempts times
Started start_in(const Scenario& s, int gait, Rng& rng, const Algorithm& alg) {
  const GaitsParams& g = s.gaits;
  const auto targets = gait_targets(g, gait);
  Started out;
  for (int a = 1; a <= g.start_attempts; ++a) {
    out.attempts = a;
    std::array<double, 4> angles{};
    for (double& th : angles) th = rng.uniform(0, 2 * kPi);
    Network net = make_quadruped(s, gait, angles, alg);
    ConvergenceWatch h{g.tolerance, g.hold};
    const std::uint64_t limit = steps_for(g.start_time + g.hold, s.cpg.step);
    for (std::uint64_t k = 0; k < limit; ++k) {
      if (!net.step()) {
        out.diverged = true;
        break;
      }
      if (h.update(net.time(), worst_phase_error(net, targets))) {
        out.entered = h.since();
        out.net.emplace(std::move(net));
        return out;
      }
    }
  }
  return out;
}

std::string pair_name(int from, int to) {
  return std::string(gait_name(from)) + "-" + gait_name(to);
}

}  // namespace

const char* gait_name(int gait) {
  static const char* names[] = {"walk", "trot", "bound"};
  return gait >= 0 && gait < kGaitCount ? names[gait] : "?";
}

const char* leg_name(int leg) {
  static const char* names[] = {"LF", "LH", "RH", "RF"};
  return leg >= 0 && leg < kLegCount ? names[leg] : "?";
}

const std::array<std::array<int, 2>, 4>& quadruped_links() {
  static const std::array<std::array<int, 2>, 4> links = {{{0, 1}, {3, 2}, {0, 3}, {1, 2}}};
  return links;
}

std::array<double, 4> gait_targets(const GaitsParams& g, int gait) {
  double p12 = 0, p43 = 0, p14 = 0;
  switch (gait) {
    case 0:
      p12 = g.walk_12, p43 = g.walk_43, p14 = g.walk_14;
      break;
    case 1:
      p12 = g.trot_12, p43 = g.trot_43, p14 = g.trot_14;
      break;
    case 2:
      p12 = g.bound_12, p43 = g.bound_43, p14 = g.bound_14;
      break;
    default:
      throw std::invalid_argument("gait index " + std::to_string(gait) + " is not 0, 1 or 2");
  }
  // theta_2 - theta_3 = (theta_1 - theta_4) + (theta_4 - theta_3) - (theta_1 - theta_2)
  return {p12, p43, p14, p14 + p43 - p12};
}

Algorithm main_algorithm(const Scenario& s) {
  return {s.cpg.amplitude_gain, s.cpg.amplitude_control, parse_adapt_rule(s.cpg.adapt_rule)};
}

Algorithm improved_algorithm(const Scenario& s) {
  return {s.gaits.improved_gain, s.gaits.improved_control, AdaptRule::seed};
}

void validate_gaits(const Scenario& s) {
  const std::string src = "scenario";
  const CpgParams& c = s.cpg;
  try {
    parse_link_type(c.link_type);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(src, 0, "cpg.link_type", e.what());
  }
  try {
    parse_adapt_rule(c.adapt_rule);
  } catch (const std::invalid_argument& e) {
    throw ConfigError(src, 0, "cpg.adapt_rule", e.what());
  }

  const double period = 1 / s.gaits.frequency;
  auto text = [](double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%g", v);
    return std::string(b);
  };
  if (c.interval < c.step * (1 - 1e-9))
    throw ConfigError(src, 0, "cpg.interval",
                      "the error sampling interval " + text(c.interval) + " s is shorter than cpg.step (" +
                          text(c.step) + " s)");
  if (c.epoch_updating && c.epoch > period * (1 + 1e-9))
    throw ConfigError(src, 0, "cpg.epoch",
                      "the epoch of " + text(c.epoch) + " s is longer than the period " + text(period) +
                          " s (1/gaits.frequency); the seed allows at most one");
  if (c.epoch_updating && c.epoch < c.interval * (1 - 1e-9))
    throw ConfigError(src, 0, "cpg.epoch",
                      "the epoch of " + text(c.epoch) +
                          " s is shorter than the sampling interval cpg.interval (" + text(c.interval) +
                          " s)");
  if (s.gaits.sample_interval < c.step * (1 - 1e-9))
    throw ConfigError(src, 0, "gaits.sample_interval", "shorter than cpg.step (" + text(c.step) + " s)");
  if (c.step > period / 20)
    throw ConfigError(src, 0, "cpg.step",
                      "a step of " + text(c.step) + " s is too coarse for a period of " + text(period) +
                          " s (at most 1/20 of it)");
}

Network make_quadruped(const Scenario& s, int gait, const std::array<double, 4>& angles,
                       const Algorithm& alg) {
  const CpgParams& c = s.cpg;
  const GaitsParams& g = s.gaits;
  NetworkSettings ns;
  ns.step = c.step;
  ns.abs_tol = c.abs_tol;
  ns.rel_tol = c.rel_tol;
  ns.amplitude_floor = c.amplitude_floor;
  ns.max_amplitude = c.max_amplitude;
  ns.amplitude_control = alg.amplitude_control;
  Network net(ns);
  const OscillatorParams p =
      OscillatorParams::from(g.frequency, g.amplitude_deg * kDeg, c.alpha, g.x_ref_deg * kDeg);
  for (double th : angles)
    net.add_oscillator(p, p.x_ref + p.amplitude() * std::sin(th), p.amplitude() * std::cos(th));
  AdaptParams ap;
  ap.eta = c.eta;
  ap.interval = c.interval;
  ap.momentum = c.momentum;
  ap.epoch_updating = c.epoch_updating;
  ap.epoch = c.epoch;
  ap.amplitude_gain = alg.amplitude_gain;
  ap.tied_backward_error = c.tied_backward_error;
  ap.rule = alg.rule;
  const LinkType type = parse_link_type(c.link_type);
  const auto targets = gait_targets(g, gait);
  for (std::size_t k = 0; k < 4; ++k) {
    const auto [i, j] = quadruped_links()[k];
    net.add_adaptive_link(static_cast<std::size_t>(i), static_cast<std::size_t>(j), targets[k], type, ap);
  }
  return net;
}

double worst_phase_error(const Network& n, const std::array<double, 4>& targets) {
  double worst = 0;
  for (std::size_t k = 0; k < 4; ++k) {
    const auto [i, j] = quadruped_links()[k];
    const double d = n.phase_difference(static_cast<std::size_t>(i), static_cast<std::size_t>(j));
    worst = std::max(worst, std::fabs(wrap_cycles(d - targets[k])));
  }
  return worst;
}

TrialResult run_transition_trial(const Scenario& s, int from, int to, int trial, const Algorithm& alg) {
  const GaitsParams& g = s.gaits;
  TrialResult r;
  r.from = from;
  r.to = to;
  r.trial = trial;
  // the stream depends on the transition and trial only, so that both variants see the same starts and
  // switches
  Rng rng(derive_seed(g.seed, static_cast<std::uint64_t>(trial), "gaits/trial/" + pair_name(from, to)));
  Started st = start_in(s, from, rng, alg);
  r.start_attempts = st.attempts;
  r.diverged = st.diverged;
  if (!st.net) {
    r.start_failed = true;
    return r;
  }
  Network& net = *st.net;
  r.start_s = st.entered;
  // a random moment after convergence: the transition time depends on the phase of the switch (seed §3.5)
  const double switch_at = net.time() + g.settle + rng.uniform(0, g.jitter);
  for (std::uint64_t k = steps_for(switch_at - net.time(), s.cpg.step); k > 0; --k) {
    if (!net.step()) {
      r.diverged = true;
      return r;
    }
  }
  r.switch_s = net.time();
  r.amplitude_deg_switch = max_amplitude_deg(net);
  const auto targets = gait_targets(g, to);
  set_gait(net, targets);
  ConvergenceWatch h{g.tolerance, g.hold};
  for (;;) {
    if (!net.step()) {
      r.diverged = true;
      break;
    }
    const double t = net.time();
    if (h.update(t, worst_phase_error(net, targets))) {
      r.converged = h.since() - r.switch_s <= g.max_time + 1e-9;
      r.time_s = h.since() - r.switch_s;
      break;
    }
    const double entered = h.since() < 0 ? t : h.since();
    if (entered - r.switch_s > g.max_time) break;
  }
  if (!r.converged) r.time_s = 0;
  r.amplitude_deg_end = max_amplitude_deg(net);
  r.weight_max_end = net.largest_weight();
  return r;
}

DriftResult run_drift(const Scenario& s, int gait, const Algorithm& alg) {
  const GaitsParams& g = s.gaits;
  DriftResult d;
  d.gait = gait;
  Rng rng(derive_seed(g.seed, static_cast<std::uint64_t>(gait), "gaits/drift"));
  Started st = start_in(s, gait, rng, alg);
  if (!st.net) return d;
  d.reached = true;
  Network& net = *st.net;
  const auto targets = gait_targets(g, gait);
  const double period = 1 / g.frequency;
  const std::uint64_t total = steps_for(g.drift_time, s.cpg.step);
  const std::uint64_t per_period = std::max<std::uint64_t>(1, steps_for(period, s.cpg.step));
  const std::uint64_t every = std::max<std::uint64_t>(1, steps_for(0.1, s.cpg.step));
  const double t0 = net.time();
  d.weight_max_start = net.largest_weight();
  // weights of the second half, for the least-squares slopes
  std::vector<double> ts;
  std::vector<std::array<double, 16>> ws;
  double a_first = 0, a_last = 0;
  std::uint64_t n_first = 0, n_last = 0;
  for (std::uint64_t k = 0; k <= total; ++k) {
    if (k > 0 && !net.step()) break;
    const double a = mean_amplitude_deg(net);
    if (k < per_period) a_first += a, ++n_first;
    if (k + per_period > total) {
      a_last += a, ++n_last;
      d.phase_error_end = std::max(d.phase_error_end, worst_phase_error(net, targets));
    }
    if (k % every == 0) {
      d.t.push_back(net.time() - t0);
      d.amplitude_deg.push_back(a);
      d.weight_max.push_back(net.largest_weight());
      if (2 * k >= total) {
        std::array<double, 16> w{};
        for (std::size_t l = 0; l < 4; ++l) {
          const LinkState ls = net.link(l);
          w[4 * l] = ls.a_ij, w[4 * l + 1] = ls.b_ij, w[4 * l + 2] = ls.a_ji, w[4 * l + 3] = ls.b_ji;
        }
        ts.push_back(net.time());
        ws.push_back(w);
      }
    }
  }
  d.amplitude_deg_start = n_first ? a_first / static_cast<double>(n_first) : kNaN;
  d.amplitude_deg_end = n_last ? a_last / static_cast<double>(n_last) : kNaN;
  d.weight_max_end = net.largest_weight();
  if (ts.size() >= 2) {
    double tm = 0;
    for (double t : ts) tm += t;
    tm /= static_cast<double>(ts.size());
    double stt = 0;
    for (double t : ts) stt += (t - tm) * (t - tm);
    for (std::size_t c = 0; c < 16; ++c) {
      double wm = 0, stw = 0;
      for (const auto& w : ws) wm += w[c];
      wm /= static_cast<double>(ws.size());
      for (std::size_t q = 0; q < ts.size(); ++q) stw += (ts[q] - tm) * (ws[q][c] - wm);
      d.weight_slope_max = std::max(d.weight_slope_max, std::fabs(stw / stt));
    }
  }
  d.diverged = net.diverged();
  if (d.diverged) d.phase_error_end = kNaN;
  return d;
}

const std::array<const char*, 34>& demo_csv_header() {
  static const std::array<const char*, 34> h = {
      "t",     "x_LF",  "x_LH",  "x_RH",  "x_RF",     "A_LF",     "A_LH",       "A_RH",     "A_RF",
      "phi12", "phi43", "phi14", "phi23", "target12", "target43", "target14",   "target23", "a12",
      "b12",   "a21",   "b21",   "a43",   "b43",      "a34",      "b34",        "a14",      "b14",
      "a41",   "b41",   "a23",   "b23",   "a32",      "b32",      "worst_error"};
  return h;
}

DemoRun run_demo(const Scenario& s, int first, int second) {
  const GaitsParams& g = s.gaits;
  DemoRun d;
  d.first = first;
  d.second = second;
  Rng rng(derive_seed(g.seed,
                      static_cast<std::uint64_t>(first) * kGaitCount + static_cast<std::uint64_t>(second),
                      "gaits/demo"));
  Started st = start_in(s, first, rng, main_algorithm(s));
  if (!st.net) return d;
  d.reached = true;
  Network& net = *st.net;
  auto targets = gait_targets(g, first);
  const std::uint64_t every = std::max<std::uint64_t>(1, steps_for(g.sample_interval, s.cpg.step));
  auto record = [&] {
    std::array<double, 34> row{};
    row[0] = net.time();
    for (std::size_t i = 0; i < 4; ++i) {
      row[1 + i] = net.x(i) / kDeg;
      row[5 + i] = net.amplitude(i) / kDeg;
    }
    for (std::size_t k = 0; k < 4; ++k) {
      const auto [i, j] = quadruped_links()[k];
      const double p = net.phase_difference(static_cast<std::size_t>(i), static_cast<std::size_t>(j));
      // unwrapped along the run (first near its target), so that 0.75 does not flip to -0.25
      const double ref = d.rows.empty() ? targets[k] : d.rows.back()[9 + k];
      row[9 + k] = ref + wrap_cycles(p - ref);
      // the target on the branch of the curve, so that both are drawn together
      row[13 + k] = row[9 + k] + wrap_cycles(targets[k] - row[9 + k]);
      const LinkState l = net.link(k);
      row[17 + 4 * k] = l.a_ij, row[18 + 4 * k] = l.b_ij, row[19 + 4 * k] = l.a_ji, row[20 + 4 * k] = l.b_ji;
    }
    row[33] = worst_phase_error(net, targets);
    d.rows.push_back(row);
  };
  // settle in the first gait, then first -> second and back, one segment each
  const std::uint64_t settle = steps_for(g.settle, s.cpg.step);
  const std::uint64_t segment = steps_for(g.demo_segment, s.cpg.step);
  auto run = [&](std::uint64_t steps, double* measured, double switched) {
    ConvergenceWatch h{g.tolerance, g.hold};
    for (std::uint64_t k = 0; k < steps; ++k) {
      if (net.steps() % every == 0) record();
      if (!net.step()) return false;
      if (measured && *measured < 0 && h.update(net.time(), worst_phase_error(net, targets)))
        *measured = h.since() - switched;
    }
    return true;
  };
  if (!run(settle, nullptr, 0)) return d;
  d.switch1_s = net.time();
  targets = gait_targets(g, second);
  set_gait(net, targets);
  if (!run(segment, &d.time1_s, d.switch1_s)) return d;
  d.switch2_s = net.time();
  targets = gait_targets(g, first);
  set_gait(net, targets);
  run(segment, &d.time2_s, d.switch2_s);
  record();
  return d;
}

TransitionStats summarise(const std::vector<TrialResult>& trials, int from, int to) {
  TransitionStats st;
  std::vector<double> times;
  for (const TrialResult& r : trials) {
    if (r.from != from || r.to != to) continue;
    ++st.trials;
    if (r.converged) times.push_back(r.time_s);
  }
  st.converged = static_cast<int>(times.size());
  if (times.empty()) {
    st.mean_s = st.sd_s = st.median_s = kNaN;
    return st;
  }
  double m = 0;
  for (double t : times) m += t;
  m /= static_cast<double>(times.size());
  double v = 0;
  for (double t : times) v += (t - m) * (t - m);
  st.mean_s = m;
  st.sd_s = times.size() > 1 ? std::sqrt(v / static_cast<double>(times.size() - 1)) : 0;
  std::sort(times.begin(), times.end());
  const std::size_t n = times.size();
  st.median_s = n % 2 ? times[n / 2] : (times[n / 2 - 1] + times[n / 2]) / 2;
  return st;
}

GaitsResult run_gaits(const Scenario& s, unsigned threads, const std::function<void(double)>& progress) {
  validate_gaits(s);
  GaitsResult res;
  res.variants.push_back({"seed", main_algorithm(s), {}, {}, {}});
  const Algorithm better = improved_algorithm(s);
  if (better.amplitude_gain > 0 || better.amplitude_control > 0)
    res.variants.push_back({"improved", better, {}, {}, {}});
  const int n = s.gaits.trials;
  std::vector<std::function<void()>> tasks;
  for (VariantResult& v : res.variants) {
    v.trials.resize(std::size_t{kGaitCount} * (kGaitCount - 1) * static_cast<std::size_t>(n));
    std::size_t slot = 0;
    for (int from = 0; from < kGaitCount; ++from)
      for (int to = 0; to < kGaitCount; ++to) {
        if (from == to) continue;
        for (int t = 0; t < n; ++t, ++slot)
          tasks.push_back(
              [&s, &v, slot, from, to, t] { v.trials[slot] = run_transition_trial(s, from, to, t, v.alg); });
      }
    v.drift.resize(kGaitCount);
    for (int gait = 0; gait < kGaitCount; ++gait)
      tasks.push_back(
          [&s, &v, gait] { v.drift[static_cast<std::size_t>(gait)] = run_drift(s, gait, v.alg); });
  }
  // bound-trot, walk-bound, trot-walk: the seed's Figs 3.3, 3.4, 3.5, and together every transition of
  // Fig 3.2
  const std::array<std::array<int, 2>, 3> demos = {{{2, 1}, {0, 2}, {1, 0}}};
  res.demos.resize(demos.size());
  for (std::size_t k = 0; k < demos.size(); ++k)
    tasks.push_back([&s, &res, &demos, k] { res.demos[k] = run_demo(s, demos[k][0], demos[k][1]); });

  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  threads = std::min<unsigned>(threads, static_cast<unsigned>(tasks.size()));
  std::atomic<std::size_t> next{0}, done{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto worker = [&] {
    for (std::size_t k; (k = next++) < tasks.size();) {
      try {
        tasks[k]();
      } catch (...) {
        std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::current_exception();
      }
      ++done;
    }
  };
  std::vector<std::thread> pool;
  if (threads > 1)
    for (unsigned i = 0; i < threads; ++i) pool.emplace_back(worker);
  if (threads <= 1) {
    worker();
  } else {
    while (done.load() < tasks.size()) {
      if (progress) progress(static_cast<double>(done.load()) / static_cast<double>(tasks.size()));
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }
  for (auto& t : pool) t.join();
  if (progress) progress(1.0);
  if (failure) std::rethrow_exception(failure);
  for (VariantResult& v : res.variants)
    for (int from = 0; from < kGaitCount; ++from)
      for (int to = 0; to < kGaitCount; ++to)
        if (from != to)
          v.stats[static_cast<std::size_t>(from)][static_cast<std::size_t>(to)] =
              summarise(v.trials, from, to);
  return res;
}

const std::array<std::array<double, kGaitCount>, kGaitCount>& seed_table() {
  static const std::array<std::array<double, kGaitCount>, kGaitCount> t = {
      {{0, 2.2, 4.6}, {1.9, 0, 3.4}, {3.4, 2.9, 0}}};
  return t;
}

namespace {

using ojson = nlohmann::ordered_json;

ojson number_or_null(double v) {
  return std::isfinite(v) ? ojson(v) : ojson(nullptr);
}

template <class F>
ojson matrix(F cell) {
  ojson m = ojson::array();
  for (int from = 0; from < kGaitCount; ++from) {
    ojson row = ojson::array();
    for (int to = 0; to < kGaitCount; ++to) row.push_back(from == to ? ojson(nullptr) : cell(from, to));
    m.push_back(row);
  }
  return m;
}

ojson trial_json(const TrialResult& r) {
  return {{"from", gait_name(r.from)},
          {"to", gait_name(r.to)},
          {"trial", r.trial},
          {"converged", r.converged},
          {"time_s", r.converged ? ojson(r.time_s) : ojson(nullptr)},
          {"start_failed", r.start_failed},
          {"start_attempts", r.start_attempts},
          {"diverged", r.diverged},
          {"start_s", r.start_failed ? ojson(nullptr) : ojson(r.start_s)},
          {"switch_s", r.start_failed ? ojson(nullptr) : ojson(r.switch_s)},
          {"amplitude_deg_switch", number_or_null(r.start_failed ? kNaN : r.amplitude_deg_switch)},
          {"amplitude_deg_end", number_or_null(r.start_failed ? kNaN : r.amplitude_deg_end)},
          {"weight_max_end", number_or_null(r.start_failed ? kNaN : r.weight_max_end)}};
}

ojson drift_json(const DriftResult& d, double nominal_deg) {
  return {{"gait", gait_name(d.gait)},
          {"reached", d.reached},
          {"diverged", d.diverged},
          {"amplitude_deg_nominal", nominal_deg},
          {"amplitude_deg_start", number_or_null(d.reached ? d.amplitude_deg_start : kNaN)},
          {"amplitude_deg_end", number_or_null(d.reached ? d.amplitude_deg_end : kNaN)},
          {"amplitude_growth_deg", number_or_null(d.reached ? d.amplitude_deg_end - nominal_deg : kNaN)},
          {"weight_max_start", number_or_null(d.reached ? d.weight_max_start : kNaN)},
          {"weight_max_end", number_or_null(d.reached ? d.weight_max_end : kNaN)},
          {"weight_slope_max_per_s", number_or_null(d.reached ? d.weight_slope_max : kNaN)},
          {"phase_error_end_cycles", number_or_null(d.reached ? d.phase_error_end : kNaN)}};
}

ojson variant_json(const Scenario& s, const VariantResult& v) {
  auto st = [&v](int f, int t) -> const TransitionStats& {
    return v.stats[static_cast<std::size_t>(f)][static_cast<std::size_t>(t)];
  };
  ojson j;
  j["amplitude_gain"] = v.alg.amplitude_gain;
  j["amplitude_control_per_s"] = v.alg.amplitude_control;
  j["mean_s"] = matrix([&](int f, int t) { return number_or_null(st(f, t).mean_s); });
  j["sd_s"] = matrix([&](int f, int t) { return number_or_null(st(f, t).sd_s); });
  j["median_s"] = matrix([&](int f, int t) { return number_or_null(st(f, t).median_s); });
  j["converged"] = matrix([&](int f, int t) { return ojson(st(f, t).fraction()); });
  j["trials_converged"] = matrix([&](int f, int t) { return ojson(st(f, t).converged); });
  ojson trials = ojson::array();
  for (const TrialResult& r : v.trials) trials.push_back(trial_json(r));
  j["trials"] = trials;
  ojson drift = ojson::array();
  for (const DriftResult& d : v.drift) drift.push_back(drift_json(d, s.gaits.amplitude_deg));
  j["drift"] = drift;
  return j;
}

}  // namespace

std::string gaits_json(const Scenario& s, const GaitsResult& r) {
  const GaitsParams& g = s.gaits;
  ojson doc;
  doc["experiment"] = "gaits";
  doc["gaits"] = {"walk", "trot", "bound"};
  doc["legs"] = {"LF", "LH", "RH", "RF"};
  doc["links"] = {{1, 2}, {4, 3}, {1, 4}, {2, 3}};
  ojson targets;
  for (int k = 0; k < kGaitCount; ++k) {
    const auto t = gait_targets(g, k);
    targets[gait_name(k)] = {{"phi12", t[0]}, {"phi43", t[1]}, {"phi14", t[2]}, {"phi23", t[3]}};
  }
  doc["targets_cycles"] = targets;
  const ojson seed_variant = variant_json(s, r.variants.at(0));
  for (const char* key : {"mean_s", "sd_s", "median_s", "converged", "trials_converged"})
    doc[key] = seed_variant[key];
  doc["seed_table_s"] = matrix([](int f, int t) {
    return ojson(seed_table()[static_cast<std::size_t>(f)][static_cast<std::size_t>(t)]);
  });
  doc["criterion"] = {{"tolerance_cycles", g.tolerance},
                      {"hold_s", g.hold},
                      {"max_time_s", g.max_time},
                      {"start_time_s", g.start_time},
                      {"start_attempts", g.start_attempts},
                      {"settle_s", g.settle},
                      {"jitter_s", g.jitter}};
  doc["algorithm"] = {{"eta", s.cpg.eta},
                      {"interval_s", s.cpg.interval},
                      {"momentum", s.cpg.momentum},
                      {"epoch_updating", s.cpg.epoch_updating},
                      {"epoch_s", s.cpg.epoch},
                      {"link_type", s.cpg.link_type},
                      {"tied_backward_error", s.cpg.tied_backward_error},
                      {"amplitude_gain", s.cpg.amplitude_gain},
                      {"amplitude_control_per_s", s.cpg.amplitude_control}};
  doc["trials"] = seed_variant["trials"];
  doc["drift"] = seed_variant["drift"];
  doc["improved"] = r.variants.size() > 1 ? variant_json(s, r.variants[1]) : ojson(nullptr);
  ojson demos = ojson::array();
  for (const DemoRun& d : r.demos) {
    const std::string name = pair_name(d.first, d.second);
    demos.push_back({{"name", name},
                     {"file", "demo_" + name + ".csv"},
                     {"reached", d.reached},
                     {"switch1_s", d.switch1_s},
                     {"switch2_s", d.switch2_s},
                     {"time1_s", d.time1_s >= 0 ? ojson(d.time1_s) : ojson(nullptr)},
                     {"time2_s", d.time2_s >= 0 ? ojson(d.time2_s) : ojson(nullptr)}});
  }
  doc["demos"] = demos;
  doc["seed"] = g.seed;
  doc["trials_per_transition"] = g.trials;
  doc["config_hash"] = config_hash(s);
  doc["version"] = version();
  doc["config"] = dump_toml(s);
  return doc.dump(1) + "\n";
}

std::string demo_csv(const DemoRun& d) {
  std::string out = csv_row(std::vector<std::string>(demo_csv_header().begin(), demo_csv_header().end()));
  char buf[32];
  for (const auto& row : d.rows) {
    std::vector<std::string> fields;
    for (std::size_t c = 0; c < row.size(); ++c) {
      std::snprintf(buf, sizeof buf, c == 0 ? "%.3f" : "%.6g", row[c]);
      fields.push_back(buf);
    }
    out += csv_row(fields);
  }
  return out;
}

std::string drift_csv(const GaitsResult& r) {
  std::vector<std::string> header = {"t_since_converged"};
  std::size_t rows = 0;
  for (const VariantResult& v : r.variants)
    for (const DriftResult& d : v.drift) {
      const std::string p = v.name + "_" + gait_name(d.gait);
      header.push_back(p + "_amplitude_deg");
      header.push_back(p + "_weight_max");
      rows = std::max(rows, d.t.size());
    }
  std::string out = csv_row(header);
  auto printed = [](const char* format, double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, format, v);
    return std::string(buf);
  };
  for (std::size_t k = 0; k < rows; ++k) {
    std::vector<std::string> fields = {printed("%.3f", 0.1 * static_cast<double>(k))};
    for (const VariantResult& v : r.variants)
      for (const DriftResult& d : v.drift) {
        fields.push_back(k < d.t.size() ? printed("%.6g", d.amplitude_deg[k]) : "");
        fields.push_back(k < d.t.size() ? printed("%.6g", d.weight_max[k]) : "");
      }
    out += csv_row(fields);
  }
  return out;
}

}  // namespace modloco::cpg
