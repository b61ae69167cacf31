#pragma once
/// The quadruped toy example of the seed's §3.5: four Eq 3.5 oscillators LF, LH, RH, RF (indices 0-3, the
/// seed's 1-4) coupled by adaptive links (1,2), (4,3), (1,4), (2,3), switched between walk, trot and bound,
/// and the time each ordered transition takes (Table 3.1(b)). Every trial draws from its own derived random
/// stream, so results do not depend on the number of threads or on the order in which trials run.
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "modloco/cpg/network.hpp"
#include "modloco/params.hpp"

namespace modloco::cpg {

inline constexpr int kGaitCount = 3;  ///< walk, trot, bound
inline constexpr int kLegCount = 4;   ///< LF, LH, RH, RF

/// "walk", "trot" or "bound" for 0, 1, 2
const char* gait_name(int gait);
/// "LF", "LH", "RH", "RF" for 0-3
const char* leg_name(int leg);

/// the four links as (i, j) pairs, 0-based: (0,1), (3,2), (0,3), (1,2)
const std::array<std::array<int, 2>, 4>& quadruped_links();

/// target phi_ij (cycles) of the four links for a gait. The seed's Table 3.1(a) gives phi_12, phi_43 and
/// phi_14; phi_23 follows from them around the loop, phi_23 = phi_14 + phi_43 - phi_12.
std::array<double, 4> gait_targets(const GaitsParams& g, int gait);

/// the algorithm run: the seed's (both zero) or with an improvement beyond the seed
struct Algorithm {
  double amplitude_gain = 0;     ///< amplitude term of the error (AdaptParams::amplitude_gain) (1)
  double amplitude_control = 0;  ///< amplitude regulation (NetworkSettings::amplitude_control) (1/s)
  AdaptRule rule = AdaptRule::seed;  ///< how the links adapt (AdaptParams::rule)
};

/// the algorithm as configured (cpg.amplitude_gain, cpg.amplitude_control, cpg.adapt_rule: the seed's by default)
Algorithm main_algorithm(const Scenario& s);
/// the improved variant (gaits.improved_gain, gaits.improved_control)
Algorithm improved_algorithm(const Scenario& s);

/// refuse a scenario the experiment cannot run, with a ConfigError naming the key (e.g. an epoch longer than
/// the period, a sampling interval shorter than the step, an unknown link type)
void validate_gaits(const Scenario& s);

/// the quadruped network in gait `gait`, oscillators on their limit cycle at the given angles (rad), weights
/// zero, run with algorithm `alg`
Network make_quadruped(const Scenario& s, int gait, const std::array<double, 4>& angles,
                       const Algorithm& alg);

/// largest |phase difference - target| over the four links (cycles); Network::worst_phase_error() is the same
/// while the links' targets are `targets`
double worst_phase_error(const Network& n, const std::array<double, 4>& targets);

/// one ordered transition trial
struct TrialResult {
  int from = 0, to = 0, trial = 0;
  int start_attempts = 0;           ///< random starts used (start_failed: all of them failed)
  bool start_failed = false;        ///< the first gait never converged, so no transition was measured
  bool diverged = false;            ///< the network diverged (see Network::diverged)
  bool converged = false;           ///< the second gait was reached within gaits.max_time and held
  double start_s = 0;               ///< time from the random start until the first gait was reached (s)
  double switch_s = 0;              ///< network time of the switch (s)
  double time_s = 0;                ///< switch to the start of the held window (s); valid when converged
  double amplitude_deg_switch = 0;  ///< largest oscillator amplitude at the switch (deg)
  double amplitude_deg_end = 0;     ///< largest oscillator amplitude at the end of the trial (deg)
  double weight_max_end = 0;        ///< largest |a_ij|, |b_ij| at the end of the trial (rad)
};

/// summary of one ordered transition over its trials
struct TransitionStats {
  int trials = 0;
  int converged = 0;
  double mean_s = 0, sd_s = 0, median_s = 0;  ///< over converged trials; NaN when none converged
  double fraction() const { return trials ? static_cast<double>(converged) / trials : 0; }
};

/// a long run in one gait after convergence, to measure the drift of amplitudes and weights (seed §3.5)
struct DriftResult {
  int gait = 0;
  bool reached = false;            ///< the gait was reached at all
  bool diverged = false;           ///< the network diverged during the run
  double amplitude_deg_start = 0;  ///< mean amplitude over the first period after convergence (deg)
  double amplitude_deg_end = 0;    ///< mean amplitude over the last period (deg)
  double weight_max_start = 0;     ///< largest |weight| at convergence (rad)
  double weight_max_end = 0;       ///< largest |weight| at the end (rad)
  double weight_slope_max = 0;     ///< largest |d weight/dt| fitted over the second half (rad/s)
  double phase_error_end = 0;      ///< worst phase error at the end (cycles)
  std::vector<double> t, amplitude_deg, weight_max;  ///< series every 0.1 s from convergence
};

/// the seed's algorithm, or the improved one, over every transition
struct VariantResult {
  std::string name;  ///< "seed" or "improved"
  Algorithm alg;
  std::vector<TrialResult> trials;  ///< (from, to, trial) in order: from-major, then to, then trial
  std::array<std::array<TransitionStats, kGaitCount>, kGaitCount> stats{};  ///< diagonal unused
  std::vector<DriftResult> drift;                                           ///< one per gait
};

/// a recorded run first -> second -> first, every gaits.sample_interval
struct DemoRun {
  int first = 0, second = 0;
  bool reached = false;                      ///< the first gait was reached from the random start
  double switch1_s = 0, switch2_s = 0;       ///< times of the two switches (s)
  double time1_s = -1, time2_s = -1;         ///< measured transition times, -1 when not converged (s)
  std::vector<std::array<double, 34>> rows;  ///< see demo_csv_header()
};

struct GaitsResult {
  std::vector<VariantResult> variants;  ///< [0] the seed's algorithm; [1] the improved one when enabled
  std::vector<DemoRun> demos;           ///< bound-trot, walk-bound, trot-walk (Figs 3.3-3.5)
};

/// one transition trial of the given variant
TrialResult run_transition_trial(const Scenario& s, int from, int to, int trial, const Algorithm& alg);
/// drift run in one gait
DriftResult run_drift(const Scenario& s, int gait, const Algorithm& alg);
/// recorded back-and-forth run
DemoRun run_demo(const Scenario& s, int first, int second);

/// statistics of a list of trials of one ordered transition
TransitionStats summarise(const std::vector<TrialResult>& trials, int from, int to);

/// everything: both variants, drift runs and demos, on up to `threads` threads (0: all cores). `progress`
/// receives the finished fraction from the calling thread.
GaitsResult run_gaits(const Scenario& s, unsigned threads = 0,
                      const std::function<void(double)>& progress = {});

/// transitions.json: matrices, every trial, drift, criterion, provenance. Byte-identical for the same
/// scenario.
std::string gaits_json(const Scenario& s, const GaitsResult& r);
/// the columns of DemoRun::rows
const std::array<const char*, 34>& demo_csv_header();
/// a demo as CSV (header line first)
std::string demo_csv(const DemoRun& d);
/// the drift series of every variant and gait as CSV, aligned on the time since convergence
std::string drift_csv(const GaitsResult& r);

/// the seed's Table 3.1(b) (s), rows from, columns to; diagonal 0
const std::array<std::array<double, kGaitCount>, kGaitCount>& seed_table();

}  // namespace modloco::cpg
