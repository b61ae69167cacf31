// Keys of the cpg (oscillator networks) and gaits (quadruped experiment) sections.
#include "config/param_registry.hpp"

namespace modloco::detail {

void register_cpg_params(ParamRegistry& r) {
  using S = Scenario;
  using C = CpgParams;
  using G = GaitsParams;
  r.add("cpg.step", &S::cpg, &C::step, 1e-5, 0.1, "s", "output step of an oscillator network");
  r.add("cpg.abs_tol", &S::cpg, &C::abs_tol, 1e-15, 1e-2, "rad", "RKF45 absolute tolerance");
  r.add("cpg.rel_tol", &S::cpg, &C::rel_tol, 0, 1e-2, "", "RKF45 relative tolerance");
  r.add("cpg.amplitude_floor", &S::cpg, &C::amplitude_floor, 1e-12, 1, "",
        "floor of the coupling normalisation, as a share of sqrt(E)");
  r.add("cpg.max_amplitude", &S::cpg, &C::max_amplitude, 1.001, 1e6, "",
        "an amplitude above this many sqrt(E) counts as diverged");
  r.add("cpg.alpha", &S::cpg, &C::alpha, 0, 1e3, "", "attraction to the limit cycle");
  r.add("cpg.eta", &S::cpg, &C::eta, 0, 10, "", "learning rate per error sample");
  r.add("cpg.interval", &S::cpg, &C::interval, 1e-5, 10, "s", "time between two error samples");
  r.add("cpg.momentum", &S::cpg, &C::momentum, 0, 0.999, "", "share of the previous weight change kept");
  r.add("cpg.epoch_updating", &S::cpg, &C::epoch_updating, 0, 1, "", "apply weight changes once per epoch");
  r.add("cpg.epoch", &S::cpg, &C::epoch, 1e-5, 100, "s", "epoch length, at most one period");
  r.add("cpg.link_type", &S::cpg, &C::link_type, 0, 0, "",
        "\"a\" forward, \"b\" recurrent, \"c\" tied recurrent");
  r.add("cpg.tied_backward_error", &S::cpg, &C::tied_backward_error, 0, 1, "",
        "type c: also descend the backward error through the tie (false: the seed's)");
  r.add("cpg.amplitude_gain", &S::cpg, &C::amplitude_gain, 0, 100, "",
        "weight of the amplitude term in the error (0: the seed's)");
  r.add("cpg.amplitude_control", &S::cpg, &C::amplitude_control, 0, 1000, "1/s",
        "rate of the amplitude regulation through E (0: the seed's oscillator)");
  r.add("cpg.adapt_rule", &S::cpg, &C::adapt_rule, 0, 0, "",
        "\"seed\" (Eq 3.8-3.11) or \"phase\": how adaptive links set their weights");
  r.quiet_at_default();
  r.add("cpg.feedback_yaw", &S::cpg, &C::feedback_yaw, -100, 100, "rad/s",
        "Tegotae contact feedback gain of the yaw oscillators (0: open loop)");
  r.quiet_at_default();
  r.add("cpg.feedback_pitch", &S::cpg, &C::feedback_pitch, -100, 100, "rad/s",
        "Tegotae contact feedback gain of the pitch oscillators (0: open loop)");
  r.quiet_at_default();

  r.add("gaits.frequency", &S::gaits, &G::frequency, 1e-3, 100, "Hz", "oscillator frequency");
  r.add("gaits.amplitude_deg", &S::gaits, &G::amplitude_deg, 1e-3, 90, "deg", "limit-cycle amplitude");
  r.add("gaits.x_ref_deg", &S::gaits, &G::x_ref_deg, -90, 90, "deg", "reference position");
  r.add("gaits.walk_12", &S::gaits, &G::walk_12, -1, 1, "cycles", "walk phi_12");
  r.add("gaits.walk_43", &S::gaits, &G::walk_43, -1, 1, "cycles", "walk phi_43");
  r.add("gaits.walk_14", &S::gaits, &G::walk_14, -1, 1, "cycles", "walk phi_14");
  r.add("gaits.trot_12", &S::gaits, &G::trot_12, -1, 1, "cycles", "trot phi_12");
  r.add("gaits.trot_43", &S::gaits, &G::trot_43, -1, 1, "cycles", "trot phi_43");
  r.add("gaits.trot_14", &S::gaits, &G::trot_14, -1, 1, "cycles", "trot phi_14");
  r.add("gaits.bound_12", &S::gaits, &G::bound_12, -1, 1, "cycles", "bound phi_12");
  r.add("gaits.bound_43", &S::gaits, &G::bound_43, -1, 1, "cycles", "bound phi_43");
  r.add("gaits.bound_14", &S::gaits, &G::bound_14, -1, 1, "cycles", "bound phi_14");
  r.add("gaits.trials", &S::gaits, &G::trials, 1, 100000, "", "trials per ordered transition");
  r.add("gaits.seed", &S::gaits, &G::seed, 0, static_cast<double>(kMaxSeed), "", "experiment seed");
  r.add("gaits.tolerance", &S::gaits, &G::tolerance, 1e-4, 0.5, "cycles",
        "convergence tolerance on every link");
  r.add("gaits.hold", &S::gaits, &G::hold, 0, 1e4, "s", "time the tolerance must hold");
  r.add("gaits.max_time", &S::gaits, &G::max_time, 1e-3, 1e5, "s", "longest transition counted as converged");
  r.add("gaits.start_time", &S::gaits, &G::start_time, 1e-3, 1e5, "s", "longest wait for the first gait");
  r.add("gaits.start_attempts", &S::gaits, &G::start_attempts, 1, 1000, "",
        "fresh random starts tried before a trial is given up");
  r.add("gaits.settle", &S::gaits, &G::settle, 0, 1e4, "s", "time in the first gait after convergence");
  r.add("gaits.jitter", &S::gaits, &G::jitter, 0, 1e4, "s", "random extra delay of the switch, uniform");
  r.add("gaits.improved_control", &S::gaits, &G::improved_control, 0, 1000, "1/s",
        "amplitude_control of the improved variant");
  r.add("gaits.improved_gain", &S::gaits, &G::improved_gain, 0, 100, "",
        "amplitude_gain of the improved variant (both 0: not run)");
  r.add("gaits.drift_time", &S::gaits, &G::drift_time, 0, 1e5, "s",
        "length of each amplitude-drift run after convergence");
  r.add("gaits.demo_segment", &S::gaits, &G::demo_segment, 1e-3, 1e4, "s",
        "time in each gait of a back-and-forth demo");
  r.add("gaits.sample_interval", &S::gaits, &G::sample_interval, 1e-5, 10, "s", "time-series sampling");
}

}  // namespace modloco::detail
