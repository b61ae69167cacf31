// Probes of the oscillator networks (docs/oscillators.md, "Faults fixed" and "The phase rule"). Not tests:
// they print measurements, including CPU times, for the docs. Each mode takes a few CPU seconds unless noted.
//
//   modloco_cpg_bench stale      error against a reference integration and CPU per step, with and without the
//                                amplitude regulation (the stale-derivative fault)
//   modloco_cpg_bench ring       ring of three, consistent targets 1/3 cycle, tied links, regulation 1/s: 20
//                                random starts, 60 s each
//   modloco_cpg_bench runaway    ring of three with inconsistent targets (1/4 cycle each): largest weight
//                                over 40 s
//   modloco_cpg_bench quadruped RULE CONTROL [TRIALS] [GAITS_SEED]
//                                Table 3.1 with rule "seed" or "phase" and regulation CONTROL (1/s):
//                                TRIALS (100) per ordered transition from the streams of `modloco gaits` with
//                                gaits.seed GAITS_SEED (1), and a drift run per gait. A few CPU seconds.
//   modloco_cpg_bench random RULE CONTROL [COUNT] [SEED]
//                                COUNT (240) random networks with consistent targets, a third each rings,
//                                chains and random trees of 3-16 oscillators (1 Hz, 15 deg, tied links), rule
//                                "seed" or "phase", regulation CONTROL (1/s): converged (every link within
//                                0.05 cycles for 1 s) within 60 s, mean time, diverged, amplitude and weights
//                                at the end. About 1-2 CPU minutes per 240 networks.
//
// The reference integration is the same network with its GSL driver reset after every step (set_state of an
// oscillator to its own value), so that every step starts from a derivative of the current right-hand side.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

#include "modloco/config.hpp"
#include "modloco/cpg/gaits.hpp"
#include "modloco/cpg/network.hpp"
#include "modloco/rng.hpp"

using namespace modloco;
using namespace modloco::cpg;

namespace {

const OscillatorParams kLeg = OscillatorParams::from(1, 15 * kPi / 180, 2, 0);

double cpu_s() {
  return static_cast<double>(std::clock()) / CLOCKS_PER_SEC;
}

// the quadruped's loop of four oscillators with tied adaptive links toward the walk, from fixed angles
Network walk_loop(double control) {
  NetworkSettings ns;
  ns.amplitude_control = control;
  Network n(ns);
  const double th[4] = {0.3, 2.0, 4.1, 5.5};
  for (double t : th) n.add_oscillator(kLeg, kLeg.amplitude() * std::sin(t), kLeg.amplitude() * std::cos(t));
  const int links[4][2] = {{0, 1}, {3, 2}, {0, 3}, {1, 2}};
  const double targets[4] = {0.75, 0.75, 0.5, 0.5};
  for (int k = 0; k < 4; ++k)
    n.add_adaptive_link(static_cast<std::size_t>(links[k][0]), static_cast<std::size_t>(links[k][1]),
                        targets[k], LinkType::tied, AdaptParams{});
  return n;
}

void stale() {
  for (double control : {0.0, 1.0}) {
    Network a = walk_loop(control), ref = walk_loop(control);
    const int steps = 20000;
    double worst = 0;
    const double c0 = cpu_s();
    for (int k = 0; k < steps; ++k) a.step();
    const double c1 = cpu_s();
    for (int k = 0; k < steps; ++k) {
      ref.step();
      ref.set_state(0, ref.x(0), ref.v(0));
    }
    const double c2 = cpu_s();
    for (std::size_t i = 0; i < a.size(); ++i)
      worst = std::max(worst, std::hypot(a.x(i) - ref.x(i), a.v(i) - ref.v(i)) / kLeg.amplitude());
    std::printf(
        "amplitude_control %g: after %g s, largest state difference to the reference %.3g of the amplitude; "
        "CPU per step %.2f us (reference %.2f us)\n",
        control, a.time(), worst, (c1 - c0) / steps * 1e6, (c2 - c1) / steps * 1e6);
  }
}

Network ring3(const double* angles, double target, double control) {
  NetworkSettings ns;
  ns.amplitude_control = control;
  Network n(ns);
  for (int i = 0; i < 3; ++i)
    n.add_oscillator(kLeg, kLeg.amplitude() * std::sin(angles[i]), kLeg.amplitude() * std::cos(angles[i]));
  for (std::size_t i = 0; i < 3; ++i)
    n.add_adaptive_link(i, (i + 1) % 3, target, LinkType::tied, AdaptParams{});
  return n;
}

// one ring of three from angles `th` (on the limit cycle) or from states `xv` (anywhere), for `seconds`
struct RingRun {
  bool blown = false, locked = false;
  double emin = 0, weight = 0, error = 0;
};
RingRun ring_run(const double* th, const double* xv, double control, double seconds) {
  Network n = ring3(th, 1.0 / 3, control);
  if (xv)
    for (std::size_t i = 0; i < 3; ++i) n.set_state(i, xv[2 * i], xv[2 * i + 1]);
  while (n.time() < seconds - 1e-9 && n.step()) {
  }
  RingRun r;
  r.emin = 1e300;
  for (std::size_t i = 0; i < 3; ++i) {
    r.emin = std::min(r.emin, n.energy(i) / kLeg.energy);
    r.error = std::max(r.error, std::fabs(wrap_cycles(n.phase_difference(i, (i + 1) % 3) - 1.0 / 3)));
  }
  r.weight = n.largest_weight();
  r.blown = n.diverged() || r.emin < 0.0101 || r.weight > 100;
  r.locked = !r.blown && r.error < 0.05;
  return r;
}

// 100 starts each: on the limit cycle at random angles, or anywhere in the square of side 2 sqrt(E), for
// regulation rates 1 and 10 per s, 60 s each
void ring() {
  for (double control : {1.0, 10.0})
    for (int anywhere = 0; anywhere < 2; ++anywhere) {
      Rng rng(derive_seed(1, static_cast<std::uint64_t>(anywhere), "cpg_bench/ring"));
      int blown = 0, locked = 0;
      double emin = 1e300, wmax = 0;
      for (int s = 0; s < 100; ++s) {
        double th[3], xv[6];
        for (double& t : th) t = rng.uniform(0, 2 * kPi);
        for (double& c : xv) c = rng.uniform(-1, 1) * kLeg.amplitude();
        const RingRun r = ring_run(th, anywhere ? xv : nullptr, control, 60);
        blown += r.blown;
        locked += r.locked;
        emin = std::min(emin, r.emin);
        wmax = std::max(wmax, r.weight);
      }
      std::printf(
          "regulation %g/s, starts %s: %d of 100 blew up, %d locked; smallest E/E0 %.3g, largest weight "
          "%.3g\n",
          control, anywhere ? "anywhere" : "on the cycle", blown, locked, emin, wmax);
    }
}

void runaway() {
  const double th[3] = {0.1, 2.0, 4.0};
  Network n = ring3(th, 0.25, 0);
  for (int s = 0; s <= 40; s += 5) {
    while (n.time() < s - 1e-9 && n.step()) {
    }
    std::printf("t %5.1f s: largest weight %.3g%s\n", n.time(), n.largest_weight(),
                n.diverged() ? " (diverged)" : "");
  }
}

const char* kShapes[] = {"ring", "chain", "tree"};

struct RandomRun {
  bool converged = false, diverged = false;
  double time = 0, amplitude_dev_deg = 0, weight = 0;
};

RandomRun random_network(int shape, int size, AdaptRule rule, double control, Rng& rng) {
  NetworkSettings ns;
  ns.amplitude_control = control;
  Network n(ns);
  std::vector<double> phase(static_cast<std::size_t>(size));
  for (double& p : phase) p = rng.uniform();
  for (int i = 0; i < size; ++i) {
    const double t = rng.uniform(0, 2 * kPi);
    n.add_oscillator(kLeg, kLeg.amplitude() * std::sin(t), kLeg.amplitude() * std::cos(t));
  }
  AdaptParams ap;
  ap.rule = rule;
  auto link = [&](int i, int j) {
    const auto a = static_cast<std::size_t>(i), b = static_cast<std::size_t>(j);
    n.add_adaptive_link(a, b, phase[a] - phase[b], LinkType::tied, ap);
  };
  for (int k = 1; k < size; ++k)
    link(k, shape == 2 ? static_cast<int>(rng.below(static_cast<std::uint64_t>(k))) : k - 1);
  if (shape == 0) link(0, size - 1);
  RandomRun r;
  ConvergenceWatch w(0.05, 1.0);
  while (n.time() < 61 - 1e-9) {
    if (!n.step()) {
      r.diverged = true;
      return r;
    }
    if (w.update(n)) {
      r.converged = true;
      r.time = w.since();
      break;
    }
  }
  // amplitudes and weights a further 5 s on
  if (!n.advance(5.0)) {
    r.diverged = true;
    return r;
  }
  for (std::size_t i = 0; i < n.size(); ++i)
    r.amplitude_dev_deg =
        std::max(r.amplitude_dev_deg, std::fabs(n.amplitude(i) - kLeg.amplitude()) * 180 / kPi);
  r.weight = n.largest_weight();
  return r;
}

int random_networks(int argc, char** argv) {
  if (argc < 4) return 2;
  const AdaptRule rule = parse_adapt_rule(argv[2]);
  const double control = std::atof(argv[3]);
  const int count = argc > 4 ? std::atoi(argv[4]) : 240;
  const std::uint64_t seed = argc > 5 ? std::strtoull(argv[5], nullptr, 10) : 1;
  int converged[3] = {0, 0, 0}, total[3] = {0, 0, 0}, diverged = 0;
  double time[3] = {0, 0, 0}, worst_time = 0, amp = 0, weight = 0;
  const double c0 = cpu_s();
  for (int k = 0; k < count; ++k) {
    Rng rng(derive_seed(seed, static_cast<std::uint64_t>(k), "cpg_bench/random"));
    const int shape = k % 3;
    const int size = 3 + static_cast<int>(rng.below(14));
    const RandomRun r = random_network(shape, size, rule, control, rng);
    ++total[shape];
    diverged += r.diverged;
    if (!r.converged) {
      std::printf("  not converged: %s of %d (network %d)%s\n", kShapes[shape], size, k,
                  r.diverged ? ", diverged" : "");
      continue;
    }
    ++converged[shape];
    time[shape] += r.time;
    worst_time = std::max(worst_time, r.time);
    amp = std::max(amp, r.amplitude_dev_deg);
    weight = std::max(weight, r.weight);
  }
  std::printf("rule %s, regulation %g/s, %d networks (seed %llu), %.1f CPU s:\n", to_string(rule), control,
              count, static_cast<unsigned long long>(seed), cpu_s() - c0);
  for (int sh = 0; sh < 3; ++sh)
    std::printf("  %-5s converged %d/%d, mean time %.2f s\n", kShapes[sh], converged[sh], total[sh],
                converged[sh] ? time[sh] / converged[sh] : 0.0);
  const int all = converged[0] + converged[1] + converged[2];
  std::printf(
      "  all   converged %d/%d (%.1f %%), %d diverged, mean time %.2f s, slowest %.2f s, largest amplitude "
      "deviation 5 s after %.3f deg, largest weight %.3g\n",
      all, count, 100.0 * all / count, diverged, all ? (time[0] + time[1] + time[2]) / all : 0.0, worst_time,
      amp, weight);
  return 0;
}

int quadruped(int argc, char** argv) {
  if (argc < 4) return 2;
  Algorithm alg;
  alg.rule = parse_adapt_rule(argv[2]);
  alg.amplitude_control = std::atof(argv[3]);
  const int trials = argc > 4 ? std::atoi(argv[4]) : 100;
  Scenario s;
  if (argc > 5) s.gaits.seed = std::strtoull(argv[5], nullptr, 10);
  const double c0 = cpu_s();
  std::vector<TrialResult> all;
  int diverged = 0;
  double amp = 0, weight = 0;
  for (int from = 0; from < kGaitCount; ++from)
    for (int to = 0; to < kGaitCount; ++to) {
      if (from == to) continue;
      for (int t = 0; t < trials; ++t) {
        const TrialResult r = run_transition_trial(s, from, to, t, alg);
        diverged += r.diverged;
        if (r.converged) amp = std::max(amp, std::fabs(r.amplitude_deg_end - s.gaits.amplitude_deg));
        weight = std::max(weight, r.weight_max_end);
        all.push_back(r);
      }
    }
  std::printf(
      "quadruped, rule %s, regulation %g/s, %d trials per transition (gaits.seed %llu), %.1f CPU s:\n",
      to_string(alg.rule), alg.amplitude_control, trials, static_cast<unsigned long long>(s.gaits.seed),
      cpu_s() - c0);
  for (int from = 0; from < kGaitCount; ++from)
    for (int to = 0; to < kGaitCount; ++to) {
      if (from == to) continue;
      const TransitionStats st = summarise(all, from, to);
      std::printf(
          "  %-5s -> %-5s converged %d/%d, mean %.2f s, sd %.2f s, median %.2f s (seed's table %.1f s)\n",
          gait_name(from), gait_name(to), st.converged, st.trials, st.mean_s, st.sd_s, st.median_s,
          seed_table()[static_cast<std::size_t>(from)][static_cast<std::size_t>(to)]);
    }
  std::printf(
      "  %d diverged; largest |amplitude - nominal| 1 s after convergence %.3f deg; largest weight %.3g\n",
      diverged, amp, weight);
  for (int gait = 0; gait < kGaitCount; ++gait) {
    const DriftResult d = run_drift(s, gait, alg);
    std::printf(
        "  drift in the %s: mean amplitude %.3f deg after convergence, %.3f deg %g s later, largest weight "
        "%.3g%s\n",
        gait_name(gait), d.amplitude_deg_start, d.amplitude_deg_end, s.gaits.drift_time, d.weight_max_end,
        d.diverged ? ", diverged" : "");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  if (mode == "stale") {
    stale();
  } else if (mode == "ring") {
    ring();
  } else if (mode == "runaway") {
    runaway();
  } else if (mode == "quadruped") {
    if (quadruped(argc, argv) != 0) {
      std::fprintf(stderr, "usage: modloco_cpg_bench quadruped seed|phase CONTROL [TRIALS] [GAITS_SEED]\n");
      return 2;
    }
  } else if (mode == "random") {
    if (random_networks(argc, argv) != 0) {
      std::fprintf(stderr, "usage: modloco_cpg_bench random seed|phase CONTROL [COUNT] [SEED]\n");
      return 2;
    }
  } else {
    std::fprintf(stderr, "usage: modloco_cpg_bench stale|ring|runaway|random ...\n");
    return 2;
  }
  return 0;
}
