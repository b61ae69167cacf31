#pragma once
/// Networks of Eq 3.5 oscillators with plain and adaptive links (seed §3.3-3.4, §5.3-5.4).
///
/// All oscillators advance together as one ODE system (GSL RKF45 inside each fixed output step), with the
/// link weights held constant during a step; adaptive links then update their weights from the new state (the
/// seed's nextState/update split). One step() per physics step is the intended use: the output step defaults
/// to the seed's 1 ms, and neither step() nor the accessors allocate.
///
/// Driving joints (a sketch):
///   Network net;                                  // NetworkSettings{.step = world step}
///   auto k = net.add_oscillator(OscillatorParams::from(1.0, 0.26), 0, 0.26);
///   ...add_adaptive_link(i, j, phi_ij, LinkType::tied, AdaptParams{})...
///   each physics step: net.step(); motor_target = net.x(k);
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string_view>

#include "modloco/cpg/oscillator.hpp"
#include "modloco/params.hpp"

namespace modloco::cpg {

/// the three link schemes of the seed's Fig 3.1
enum class LinkType {
  forward,    ///< (a): weights (a_ij, b_ij) act on i from j; j does not feel i
  recurrent,  ///< (b): also (a_ji, b_ji) on j from i, adapted on their own toward phi_ji = -phi_ij
  tied,       ///< (c): backward weights tied to the forward ones, a_ji = -a_ij and b_ji = b_ij
};

/// "a", "b" or "c" (the seed's figure labels)
const char* to_string(LinkType t);
/// parse "a"/"forward", "b"/"recurrent", "c"/"tied"; throws std::invalid_argument otherwise
LinkType parse_link_type(std::string_view s);

/// how an adaptive link sets its weights: the enum, its parser and to_string live in the params layer
/// (modloco/params.hpp), beside the name list the scenario's check uses
using modloco::AdaptRule;
using modloco::parse_adapt_rule;
using modloco::to_string;

/// constants of the adaptive algorithm (Eq 3.8-3.11, or the phase rule)
struct AdaptParams {
  AdaptRule rule = AdaptRule::seed;  ///< the seed's algorithm, or the phase rule beside it
  double eta = 1e-3;                 ///< learning rate per error sample (1); seed: 0.001
  double interval = 0.01;      ///< time between two error samples (s), whole steps; seed silent, see docs
  double momentum = 0.7;       ///< mu, share of the previous weight change kept (1); seed: 0.7
  bool epoch_updating = true;  ///< accumulate the changes and apply them once per epoch (seed §3.4.3)
  double epoch = 0.1;          ///< epoch length (s), rounded to whole steps; at most one period; seed: 0.1
  double amplitude_gain = 0;   ///< lambda of the optional amplitude term of the error (1); 0: the seed's
  /// tied links (c) only: false, the forward weights learn from E_i alone and the backward ones copy them
  /// (the seed's reading); true, the gradient of E_i^2 + E_j^2 through the tie, whose cycle average cancels
  /// (docs/oscillators.md)
  bool tied_backward_error = false;
  /// seed rule: every weight is clamped to [-max_weight, max_weight] after each change, and the link counts
  /// the changes that hit the bound (LinkState::clamped) (x unit); 0: unbounded, the seed's
  double max_weight = 0;
  /// phase rule: the size sqrt(a^2 + b^2) of a link's weights, as a share of sqrt(E) of the oscillators it
  /// drives, divided by the number of links driving the busier of them (1)
  double coupling = 1;
  /// phase rule: the phase error at which a link pulls hardest (cycles, in (0, 1/2)); a smaller error is
  /// pulled in proportionally, a larger one less and less, so that twisted states of rings are unstable. A
  /// link on a loop of phase-rule links whose shortest length is L gets at most 1/(2 L) (docs/oscillators.md)
  double lock_width = 0.125;
};

/// throws std::invalid_argument naming the bad value unless eta >= 0, 0 <= mu < 1, interval > 0, epoch > 0,
/// gain >= 0, max_weight >= 0, coupling >= 0 and 0 < lock_width < 1/2
void validate(const AdaptParams& p);

/// integration settings of a network
struct NetworkSettings {
  double step = 0.001;            ///< output step, one step() call (s); the seed's physics step is 1 ms
  double abs_tol = 1e-9;          ///< RKF45 absolute error per internal step (x unit)
  double rel_tol = 1e-9;          ///< RKF45 relative error per internal step (1)
  double amplitude_floor = 1e-6;  ///< the normalisation of Gamma uses max(A_j, floor sqrt(E_j)) (1), see docs
  double max_amplitude = 10;      ///< an amplitude above this many sqrt(E) counts as diverged (1)
  /// rate kappa (1/s) of the amplitude regulation, an option beyond the seed (0 = off, the seed's model).
  /// Each step the energy used in Eq 3.5 is scaled by exp(kappa step (1 - A^2/E)), so that the amplitude
  /// returns to sqrt(E) even while the couplings pump energy into the oscillator, within [E/4, 4 E]; see
  /// docs/oscillators.md.
  double amplitude_control = 0;
  /// with amplitude_control > 0 and links of the phase rule: the regulation also takes the power those links
  /// feed in (which the rule knows) off the energy at once, the integral part only the rest; false: the
  /// integral part alone, as for the seed's rule (docs/oscillators.md)
  bool feed_forward = true;
};

/// a link's current weights: a_ij, b_ij act on oscillator i from j; a_ji, b_ji on j from i (zero for forward)
struct LinkState {
  std::size_t i = 0;  ///< driven oscillator of the forward weights
  std::size_t j = 0;  ///< source oscillator of the forward weights
  LinkType type = LinkType::forward;
  bool adaptive = false;  ///< false: plain weights that never change
  double target = 0;      ///< target phase difference phi_ij = (theta_i - theta_j)/(2 pi) (cycles)
  double a_ij = 0, b_ij = 0, a_ji = 0, b_ji = 0;  ///< weights (x unit)
  /// last error E_i of Eq 3.7 toward the target (x unit); phase rule: the phase error psi - psi* (cycles)
  double error_i = 0;
  /// last error E_j toward -target, recurrent links only (x unit); phase rule: -error_i (cycles)
  double error_j = 0;
  std::uint64_t clamped = 0;  ///< weight changes that hit AdaptParams::max_weight (seed rule) (1)
  /// phase rule: the lock width in force, AdaptParams::lock_width or less on a loop (cycles); 0 otherwise
  double lock_width = 0;
};

class Network {
 public:
  /// throws std::invalid_argument for a non-positive step or tolerance
  explicit Network(const NetworkSettings& settings = {});
  ~Network();
  Network(Network&&) noexcept;
  Network& operator=(Network&&) noexcept;
  Network(const Network&) = delete;
  Network& operator=(const Network&) = delete;

  /// add an oscillator in state (x0, v0); returns its index. Throws std::invalid_argument for bad parameters.
  std::size_t add_oscillator(const OscillatorParams& p, double x0, double v0);
  /// add a plain link of the given type with constant weights; returns its index
  std::size_t add_link(std::size_t i, std::size_t j, LinkType type, double a_ij, double b_ij, double a_ji = 0,
                       double b_ji = 0);
  /// add an adaptive link toward phi_ij (cycles), weights starting at zero; returns its index.
  /// Throws std::invalid_argument for bad parameters or an epoch longer than either oscillator's period.
  std::size_t add_adaptive_link(std::size_t i, std::size_t j, double phi_ij, LinkType type,
                                const AdaptParams& p);

  /// change an adaptive link's target phase difference phi_ij (cycles), e.g. to switch gait
  void set_target(std::size_t link, double phi_ij);
  /// overwrite a link's weights (tied links take a_ji = -a_ij, b_ji = b_ij whatever is passed)
  void set_weights(std::size_t link, double a_ij, double b_ij, double a_ji = 0, double b_ji = 0);
  /// overwrite an oscillator's state (x unit)
  void set_state(std::size_t i, double x, double v);
  /// stop or resume the weight updates of every adaptive link (accumulated changes are kept)
  void set_learning(bool on);

  /// advance by settings().step: integrate, then update the adaptive weights. Returns false, and does nothing
  /// more, once the integration has failed, the state is no longer finite or an amplitude exceeds
  /// max_amplitude sqrt(E) (see diverged()).
  bool step();
  /// advance by `dt` (s), any finite duration >= 0: as many steps as bring the total of all durations asked
  /// of advance() nearest to whole steps (halves round up), so that the remainder carries over and repeated
  /// calls do not drift. Throws std::invalid_argument for a negative or non-finite dt. Returns false as soon
  /// as a step fails.
  bool advance(double dt);

  const NetworkSettings& settings() const;
  /// time since construction (s), a whole number of steps
  double time() const;
  std::uint64_t steps() const;
  /// the integration failed, produced a non-finite state or an amplitude beyond max_amplitude sqrt(E)
  bool diverged() const;
  std::size_t size() const;
  std::size_t link_count() const;

  const OscillatorParams& params(std::size_t i) const;
  /// position x_i (x unit)
  double x(std::size_t i) const;
  /// v_i = tau dx_i/dt (x unit)
  double v(std::size_t i) const;
  /// estimated amplitude A_i = ((x_i - x~_i)^2 + v_i^2)^(1/2) (x unit)
  double amplitude(std::size_t i) const;
  /// relative amplitude growth (A_i - sqrt(E_i)) / sqrt(E_i) against the nominal E_i (1)
  double beta(std::size_t i) const;
  /// the energy Eq 3.5 currently uses: E_i, or its regulated value when amplitude_control > 0 (x unit^2)
  double energy(std::size_t i) const;
  /// oscillation angle theta_i, x_i - x~_i = A_i sin(theta_i), v_i = A_i cos(theta_i) (rad, in (-pi, pi])
  double angle(std::size_t i) const;
  /// estimated phase phi_i assuming x_i = A_i sin(2 pi nu_i t + phi_i) + x~_i (rad, in (-pi, pi])
  double phase(std::size_t i) const;
  /// phase difference (theta_i - theta_j)/(2 pi) wrapped into (-1/2, 1/2] (cycles)
  double phase_difference(std::size_t i, std::size_t j) const;
  /// d2x_i/dt2 of Eq 3.5 at the current state and weights (x unit/s^2)
  double acceleration(std::size_t i) const;
  /// sum of the couplings Gamma acting on i at the current state and weights (x unit)
  double coupling_sum(std::size_t i) const;

  LinkState link(std::size_t k) const;
  /// |phase_difference(i, j) - target| of link k, wrapped into [0, 1/2] (cycles); 0 for a plain link
  double phase_error(std::size_t k) const;
  /// the largest phase_error over all adaptive links (cycles); 0 without any
  double worst_phase_error() const;
  /// the largest |a_ij|, |b_ij|, |a_ji|, |b_ji| over all links (x unit): with the seed's rule, a value that
  /// keeps rising says that some targets cannot be met
  double largest_weight() const;

  /// FNV-1a over everything that determines the future: time, states, energies, weights, targets, the
  /// accumulated and the momentum memory of the adaptive links, the remainder of advance(), the learning and
  /// diverged flags and the integrator's step size. Equal hashes mean bit-identical runs.
  std::uint64_t state_hash() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// convergence of any network: the worst phase error of its adaptive links below `tolerance` (cycles) without
/// a break for `hold` (s). Feed it after every step.
class ConvergenceWatch {
 public:
  ConvergenceWatch(double tolerance, double hold) : tol_(tolerance), hold_(hold) {}
  /// true once the worst phase error has stayed below the tolerance for `hold`
  bool update(const Network& n) { return update(n.time(), n.worst_phase_error()); }
  /// the same for an error measured by the caller (cycles) at time t (s)
  bool update(double t, double error) {
    if (!(error < tol_)) {
      since_ = -1;
      return false;
    }
    if (since_ < 0) since_ = t;
    return t - since_ >= hold_ - 1e-9;
  }
  /// start of the current window below the tolerance (s); -1 outside one
  double since() const { return since_; }

 private:
  double tol_, hold_;
  double since_ = -1;
};

}  // namespace modloco::cpg
