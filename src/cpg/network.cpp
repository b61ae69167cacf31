// Oscillator networks: one GSL ODE system for all oscillators, adaptive weights updated between steps.
#include "modloco/cpg/network.hpp"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "modloco/rng.hpp"

namespace modloco::cpg {

namespace {

[[noreturn]] void refuse(const std::string& msg) {
  throw std::invalid_argument(msg);
}

std::string num(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

// GSL's default handler aborts the process; a failed step must come back as a status instead
void gsl_errors_as_status() {
  static std::once_flag once;
  std::call_once(once, [] { gsl_set_error_handler_off(); });
}

struct Link {
  LinkState s;
  AdaptParams ap;
  std::uint64_t epoch_steps = 1;
  double acc[4] = {0, 0, 0, 0};   // accumulated 2 eta E dGamma/dw for a_ij, b_ij, a_ji, b_ji
  double prev[4] = {0, 0, 0, 0};  // last applied change, for the momentum
  std::uint64_t sample_steps = 1;
  // phase rule: the cycle-averaged power tau dA/dt the link's weights feed into each oscillator it drives, as
  // set at the last sample (x unit), for the regulation's feed-forward
  double pump = 0;
};

// how far the amplitude regulation may move an energy from its nominal value, either way (1). Needing more
// means the couplings pump far harder than the oscillator should hold. With E/100 allowed, the seed's rule
// stuck in a ring's twisted state drove the energy there: the error of Eq 3.7, computed with that energy,
// grew as E/E_regulated and fed the weights until the run diverged. Beyond the range the amplitude grows as
// in the seed's oscillator instead, which is how the seed's rule leaves the twisted state.
constexpr double kEnergyRange = 4;

// the phase rule's shaping c(e) of a phase error e in (-5 pi/6, 7 pi/6] (rad) for a lock width w (rad): the
// link pulls the phase difference back at a rate proportional to sin(c(e)). c rises linearly to pi/2 at
// |e| = w, so the pull is strongest there, then on by pi/3 per pi - w: at |e| = pi the pull is still half its
// peak, so anti-phase is no resting point, and beyond w a larger error pulls less, which makes the twisted
// states of a ring unstable. Odd; below 7 pi/6 c stays below pi, so the pull never changes sign.
double shaped(double e, double w) {
  const double m = std::fabs(e);
  const double c = m <= w ? kPi / 2 * m / w : kPi / 2 + kPi / 3 * (m - w) / (kPi - w);
  return e < 0 ? -c : c;
}

}  // namespace

const char* to_string(LinkType t) {
  switch (t) {
    case LinkType::forward:
      return "a";
    case LinkType::recurrent:
      return "b";
    case LinkType::tied:
      return "c";
  }
  return "?";
}

LinkType parse_link_type(std::string_view s) {
  if (s == "a" || s == "forward") return LinkType::forward;
  if (s == "b" || s == "recurrent") return LinkType::recurrent;
  if (s == "c" || s == "tied") return LinkType::tied;
  refuse("link type must be \"a\" (forward), \"b\" (recurrent) or \"c\" (tied), not \"" + std::string(s) +
         "\"");
}

void validate(const AdaptParams& p) {
  if (!(p.eta >= 0) || !std::isfinite(p.eta))
    refuse("adaptive link: the learning rate eta must be finite and non-negative, while a value of " +
           num(p.eta) + " was given");
  if (!(p.momentum >= 0 && p.momentum < 1))
    refuse("adaptive link: the momentum mu must be in [0, 1), while a value of " + num(p.momentum) +
           " was given");
  if (!(p.epoch > 0) || !std::isfinite(p.epoch))
    refuse("adaptive link: the epoch must be finite and positive (s), while a value of " + num(p.epoch) +
           " was given");
  if (!(p.interval > 0) || !std::isfinite(p.interval))
    refuse("adaptive link: the sampling interval must be finite and positive (s), while a value of " +
           num(p.interval) + " was given");
  if (!(p.amplitude_gain >= 0) || !std::isfinite(p.amplitude_gain))
    refuse("adaptive link: the amplitude gain must be finite and non-negative, while a value of " +
           num(p.amplitude_gain) + " was given");
  if (!(p.max_weight >= 0) || !std::isfinite(p.max_weight))
    refuse(
        "adaptive link: the weight bound max_weight must be finite and non-negative (0: none), while a value "
        "of " +
        num(p.max_weight) + " was given");
  if (!(p.coupling >= 0) || !std::isfinite(p.coupling))
    refuse("adaptive link: the phase rule's coupling must be finite and non-negative, while a value of " +
           num(p.coupling) + " was given");
  if (!(p.lock_width > 0 && p.lock_width < 0.5))
    refuse("adaptive link: the phase rule's lock width must be in (0, 1/2) cycles, while a value of " +
           num(p.lock_width) + " was given");
}

struct Network::Impl {
  NetworkSettings set;
  std::vector<OscillatorParams> osc;
  std::vector<double> y;               // x_0, v_0, x_1, v_1, ...
  std::vector<OscillatorParams> live;  // osc with the regulated energy (equal to osc without regulation)
  std::vector<Link> links;
  std::vector<double> gamma;  // workspace: coupling sums
  std::vector<double> norm;   // workspace: the normaliser of each oscillator's Gamma
  std::vector<int> drivers;   // links acting on each oscillator, for the phase rule's share of the coupling
  // the regulation's integral state, each oscillator's energy before the feed-forward; used only while a
  // phase-rule link exists (`has_phase_rule`), otherwise the regulated energy is live[i].energy itself
  std::vector<double> reg;
  std::vector<double> pump;     // workspace: the phase-rule links' power into each oscillator (x unit)
  bool has_phase_rule = false;  // some adaptive link follows the phase rule
  bool widths_stale = true;     // links were added since the phase rule's lock widths were set
  gsl_odeiv2_system sys{};
  gsl_odeiv2_driver* drv = nullptr;
  std::uint64_t n = 0;
  bool diverged = false;
  bool learning = true;
  double carry = 0;  // what advance() asked for beyond the whole steps it took (s), in [-step/2, step/2)

  ~Impl() {
    if (drv) gsl_odeiv2_driver_free(drv);
  }

  double sx(std::size_t j, const double* s) const {
    return (s[2 * j] - osc[j].x_ref) / coupling_norm(osc[j], s[2 * j], s[2 * j + 1], set.amplitude_floor);
  }
  double sv(std::size_t j, const double* s) const {
    return s[2 * j + 1] / coupling_norm(osc[j], s[2 * j], s[2 * j + 1], set.amplitude_floor);
  }

  // each oscillator's normaliser once per right-hand side (one hypot each, however many links it has); the
  // divisions stay as in sx and sv, so the sums are the same to the bit
  void couplings(const double* s, std::vector<double>& g) {
    std::fill(g.begin(), g.end(), 0.0);
    for (std::size_t j = 0; j < osc.size(); ++j)
      norm[j] = coupling_norm(osc[j], s[2 * j], s[2 * j + 1], set.amplitude_floor);
    for (const Link& l : links) {
      const std::size_t i = l.s.i, j = l.s.j;
      g[i] += l.s.a_ij * ((s[2 * j] - osc[j].x_ref) / norm[j]) + l.s.b_ij * (s[2 * j + 1] / norm[j]);
      if (l.s.type != LinkType::forward)
        g[j] += l.s.a_ji * ((s[2 * i] - osc[i].x_ref) / norm[i]) + l.s.b_ji * (s[2 * i + 1] / norm[i]);
    }
  }

  // the coupling sum of one oscillator, without a workspace
  double coupling_of(std::size_t k, const double* s) const {
    double g = 0;
    for (const Link& l : links) {
      if (l.s.i == k) g += l.s.a_ij * sx(l.s.j, s) + l.s.b_ij * sv(l.s.j, s);
      if (l.s.j == k && l.s.type != LinkType::forward) g += l.s.a_ji * sx(l.s.i, s) + l.s.b_ji * sv(l.s.i, s);
    }
    return g;
  }

  static int rhs(double, const double y[], double dydt[], void* self) {
    auto* m = static_cast<Impl*>(self);
    m->couplings(y, m->gamma);
    for (std::size_t i = 0; i < m->osc.size(); ++i) {
      const OscillatorParams& p = m->live[i];
      dydt[2 * i] = y[2 * i + 1] / p.tau;
      dydt[2 * i + 1] = tau_vdot(p, y[2 * i], y[2 * i + 1], m->gamma[i]) / p.tau;
    }
    return GSL_SUCCESS;
  }

  void ensure_driver() {
    if (drv) return;
    sys = gsl_odeiv2_system{&Impl::rhs, nullptr, y.size(), this};
    drv = gsl_odeiv2_driver_alloc_y_new(&sys, gsl_odeiv2_step_rkf45, set.step, set.abs_tol, set.rel_tol);
    if (!drv) throw std::runtime_error("oscillator network: cannot allocate the GSL driver");
  }
  void drop_driver() {
    if (drv) gsl_odeiv2_driver_free(drv);
    drv = nullptr;
  }
  // GSL's evolve starts each step from the derivative it computed at the end of the previous one; once the
  // weights, energies or state change, that derivative belongs to another right-hand side and must be
  // recomputed (the step-size memory is kept: it is still a good guess)
  void rhs_changed() {
    if (drv) gsl_odeiv2_driver_reset(drv);
  }

  // Eq 3.7 for oscillator i asked to be at angle theta_hat with its current amplitude. The measured tau dv/dt
  // and the prediction share the same coupling sum, which therefore cancels: it is left out of both.
  double error(std::size_t i, double theta_hat, double gain) const {
    const OscillatorParams& p = live[i];
    const double x = y[2 * i], v = y[2 * i + 1];
    const double a = cpg::amplitude(p, x, v);
    const double x_hat = p.x_ref + a * std::sin(theta_hat);
    const double v_hat = a * std::cos(theta_hat);
    double e = tau_vdot(p, x, v, 0) - tau_vdot(p, x_hat, v_hat, 0);
    // the optional amplitude term: an error in phase with v_i, so its gradient shrinks the weights that feed
    // energy into i while the amplitude is above sqrt(E)
    const double e0 = osc[i].energy;
    if (gain > 0) e -= gain * (a * a - e0) / e0 * v;
    return e;
  }

  // error samples every sample_steps, weight changes every epoch_steps (or with every sample without epochs);
  // both counted in network steps so that they never drift apart
  // returns whether any weight changed
  bool adapt() {
    const double* s = y.data();
    bool changed = false;
    if (has_phase_rule && widths_stale) loop_widths();
    for (Link& l : links) {
      if (!l.s.adaptive) continue;
      if (l.ap.rule == AdaptRule::phase) {
        if (n % l.sample_steps == 0) changed |= phase_weights(l, s);
        continue;
      }
      if (n % l.sample_steps == 0) sample(l, s);
      const bool apply = l.ap.epoch_updating ? n % l.epoch_steps == 0 : n % l.sample_steps == 0;
      if (apply) changed |= apply_changes(l);
    }
    return changed;
  }

  // The phase rule's lock width of each link: AdaptParams::lock_width, but at most 1/(2 L) cycles for a link
  // on a loop whose shortest length is L links. On a loop of L links with consistent targets a twisted
  // state (the phase differences one whole cycle off around the loop) has errors near 1/L on every link; it
  // is unstable only where a larger error pulls less, i.e. beyond the lock width. The loops are those of
  // the phase-rule links (either direction), found by a breadth-first search around each link.
  void loop_widths() {
    widths_stale = false;
    const std::size_t nv = osc.size();
    std::vector<std::vector<std::pair<std::size_t, std::size_t>>> adj(nv);  // (neighbour, link)
    for (std::size_t k = 0; k < links.size(); ++k) {
      const Link& l = links[k];
      if (!l.s.adaptive || l.ap.rule != AdaptRule::phase) continue;
      adj[l.s.i].push_back({l.s.j, k});
      adj[l.s.j].push_back({l.s.i, k});
    }
    std::vector<int> dist(nv);
    std::vector<std::size_t> queue;
    for (std::size_t k = 0; k < links.size(); ++k) {
      Link& l = links[k];
      if (!l.s.adaptive || l.ap.rule != AdaptRule::phase) continue;
      // shortest path from i to j without this link
      std::fill(dist.begin(), dist.end(), -1);
      queue.assign(1, l.s.i);
      dist[l.s.i] = 0;
      for (std::size_t q = 0; q < queue.size() && dist[l.s.j] < 0; ++q)
        for (const auto& [v, via] : adj[queue[q]])
          if (via != k && dist[v] < 0) {
            dist[v] = dist[queue[q]] + 1;
            queue.push_back(v);
          }
      double w = l.ap.lock_width;
      if (dist[l.s.j] > 0) w = std::min(w, 0.5 / (dist[l.s.j] + 1));
      l.s.lock_width = w;
    }
  }

  // The phase rule (docs/oscillators.md): with Gamma = a sin(theta_j) + b cos(theta_j) on the limit cycle,
  // the cycle average of a tied link's pull on psi = theta_i - theta_j is -(R/tau)(1/A_i + 1/A_j)/2 cos(psi -
  // beta) for (a, b) = R (cos beta, sin beta). Choosing beta = psi* + pi/2 + e - c(e) for the phase error e =
  // psi - psi* makes that pull -sin(c(e)): zero only on the target, steepest near it, and the weights never
  // longer than R. Forward links pull half as hard (only i moves); recurrent ones get the tied link's
  // weights.
  bool phase_weights(Link& l, const double* s) {
    const std::size_t i = l.s.i, j = l.s.j;
    const double psi = 2 * kPi * l.s.target;
    const double e = wrap_angle(cpg::angle(osc[i], s[2 * i], s[2 * i + 1]) -
                                cpg::angle(osc[j], s[2 * j], s[2 * j + 1]) - psi);
    l.s.error_i = e / (2 * kPi);
    l.s.error_j = -l.s.error_i;
    double r = osc[i].amplitude() / std::max(1, drivers[i]);
    if (l.s.type != LinkType::forward) r = std::min(r, osc[j].amplitude() / std::max(1, drivers[j]));
    r *= l.ap.coupling;
    // errors up to 30 deg beyond anti-phase on the negative side count as positive ones, so that every link
    // near anti-phase turns the same way: two links of a loop that must both cross half a cycle (trot <->
    // bound) would otherwise pull against each other through the loop (trot -> bound took 5.8 s instead
    // of 1.3 s)
    const double eb = e <= -kPi * 5 / 6 ? e + 2 * kPi : e;
    const double c = shaped(eb, 2 * kPi * l.s.lock_width);
    const double beta = psi + kPi / 2 + eb - c;
    const double a = r * std::cos(beta), b = r * std::sin(beta);
    // beta - psi = pi/2 - c(eb) (mod 2 pi), so the cycle average of Gamma cos(theta_i) is (r/2) cos(c(eb)),
    // the same on j through the backward weights
    l.pump = r / 2 * std::cos(c);
    const bool changed = a != l.s.a_ij || b != l.s.b_ij;
    l.s.a_ij = a;
    l.s.b_ij = b;
    l.s.a_ji = l.s.type == LinkType::forward ? 0 : -a;
    l.s.b_ji = l.s.type == LinkType::forward ? 0 : b;
    return changed;
  }

  void sample(Link& l, const double* s) {
    const std::size_t i = l.s.i, j = l.s.j;
    const double psi = 2 * kPi * l.s.target;
    const double ti = cpg::angle(osc[i], s[2 * i], s[2 * i + 1]);
    const double tj = cpg::angle(osc[j], s[2 * j], s[2 * j + 1]);
    double g[4] = {0, 0, 0, 0};
    const double ei = error(i, tj + psi, l.ap.amplitude_gain);
    l.s.error_i = ei;
    // dGamma_j/da_ij = (x_j - x~_j)/A_j: the true derivative, where the seed's Eq 3.8 prints x_j
    g[0] = ei * sx(j, s);
    g[1] = ei * sv(j, s);
    if (l.s.type != LinkType::forward) {
      const double ej = error(j, ti - psi, l.ap.amplitude_gain);
      l.s.error_j = ej;
      if (l.s.type == LinkType::recurrent) {
        g[2] = ej * sx(i, s);
        g[3] = ej * sv(i, s);
      } else if (l.ap.tied_backward_error) {
        // a_ji = -a_ij and b_ji = b_ij: the chain rule adds the backward error with those signs
        g[0] -= ej * sx(i, s);
        g[1] += ej * sv(i, s);
      }
    }
    for (int k = 0; k < 4; ++k) l.acc[k] += 2 * l.ap.eta * g[k];
  }

  // returns whether any weight changed
  bool apply_changes(Link& l) {
    double* w[4] = {&l.s.a_ij, &l.s.b_ij, &l.s.a_ji, &l.s.b_ji};
    bool changed = false, clamped = false;
    for (int k = 0; k < 4; ++k) {
      double d = l.acc[k] + l.ap.momentum * l.prev[k];
      const double before = *w[k];
      double after = before + d;
      // at the bound the momentum keeps only the change actually made, so it does not keep pushing outward
      if (l.ap.max_weight > 0 && std::fabs(after) > l.ap.max_weight) {
        after = std::copysign(l.ap.max_weight, after);
        d = after - before;
        clamped = true;
      }
      *w[k] = after;
      changed |= d != 0;
      l.prev[k] = d;
      l.acc[k] = 0;
    }
    if (clamped) ++l.s.clamped;
    if (l.s.type == LinkType::tied) {
      l.s.a_ji = -l.s.a_ij;
      l.s.b_ji = l.s.b_ij;
    } else if (l.s.type == LinkType::forward) {
      l.s.a_ji = l.s.b_ji = 0;
    }
    return changed;
  }

  // amplitude regulation: a multiplicative step keeps the energy positive; the clamp bounds what it may do
  // returns whether any energy changed
  bool regulate() {
    const double k = set.amplitude_control * set.step;
    bool changed = false;
    if (has_phase_rule && set.feed_forward) return regulate_with_feed_forward(k);
    for (std::size_t i = 0; i < osc.size(); ++i) {
      const double a = cpg::amplitude(osc[i], y[2 * i], y[2 * i + 1]);
      const double e = std::clamp(live[i].energy * std::exp(k * (1 - a * a / osc[i].energy)),
                                  osc[i].energy / kEnergyRange, osc[i].energy * kEnergyRange);
      changed |= e != live[i].energy;
      live[i].energy = e;
    }
    return changed;
  }

  // The phase rule knows the power its weights feed in: tau dA/dt averages to -(alpha/2)(A^2 - E')/E' A + P
  // for an energy E' in Eq 3.5 and a cycle-averaged coupling power P. For the amplitude to rest at sqrt(E)
  // the energy must be E' = E / (1 + 2 P / (alpha sqrt(E))). The integral controller runs as without the
  // feed-forward, on its own state `reg`, and only takes up what the average misses; both stay in the range.
  bool regulate_with_feed_forward(double k) {
    std::fill(pump.begin(), pump.end(), 0.0);
    for (const Link& l : links) {
      if (!l.s.adaptive || l.ap.rule != AdaptRule::phase) continue;
      pump[l.s.i] += l.pump;
      if (l.s.type != LinkType::forward) pump[l.s.j] += l.pump;
    }
    bool changed = false;
    for (std::size_t i = 0; i < osc.size(); ++i) {
      const double e0 = osc[i].energy;
      const double a = cpg::amplitude(osc[i], y[2 * i], y[2 * i + 1]);
      reg[i] = std::clamp(reg[i] * std::exp(k * (1 - a * a / e0)), e0 / kEnergyRange, e0 * kEnergyRange);
      const double ff = osc[i].alpha > 0 ? 1 + 2 * pump[i] / (osc[i].alpha * osc[i].amplitude()) : 1;
      const double e =
          ff > 0 ? std::clamp(reg[i] / ff, e0 / kEnergyRange, e0 * kEnergyRange) : e0 * kEnergyRange;
      changed |= e != live[i].energy;
      live[i].energy = e;
    }
    return changed;
  }

  bool healthy() const {
    for (std::size_t i = 0; i < osc.size(); ++i) {
      const double x = y[2 * i], v = y[2 * i + 1];
      if (!std::isfinite(x) || !std::isfinite(v)) return false;
      if (cpg::amplitude(osc[i], x, v) > set.max_amplitude * osc[i].amplitude()) return false;
    }
    return true;
  }

  void check_osc(std::size_t i, const char* what) const {
    if (i >= osc.size())
      refuse(std::string("oscillator network: ") + what + " index " + std::to_string(i) + " out of range (" +
             std::to_string(osc.size()) + " oscillators)");
  }
  const Link& check_link(std::size_t k) const {
    if (k >= links.size())
      refuse("oscillator network: link index " + std::to_string(k) + " out of range (" +
             std::to_string(links.size()) + " links)");
    return links[k];
  }
  Link& check_link(std::size_t k) { return const_cast<Link&>(std::as_const(*this).check_link(k)); }
};

Network::Network(const NetworkSettings& settings) : impl_(std::make_unique<Impl>()) {
  gsl_errors_as_status();
  if (!(settings.step > 0) || !std::isfinite(settings.step))
    refuse("oscillator network: the step must be finite and positive (s), while a value of " +
           num(settings.step) + " was given");
  if (!(settings.abs_tol > 0) || !(settings.rel_tol >= 0))
    refuse("oscillator network: the tolerances must be positive");
  if (!(settings.amplitude_floor > 0))
    refuse("oscillator network: the amplitude floor must be positive, while a value of " +
           num(settings.amplitude_floor) + " was given");
  if (!(settings.amplitude_control >= 0) || !std::isfinite(settings.amplitude_control))
    refuse(
        "oscillator network: the amplitude control rate must be finite and non-negative (1/s), while a value "
        "of " +
        num(settings.amplitude_control) + " was given");
  if (!(settings.max_amplitude > 1))
    refuse("oscillator network: the divergence limit max_amplitude must be above 1, while a value of " +
           num(settings.max_amplitude) + " was given");
  impl_->set = settings;
}

Network::~Network() = default;
Network::Network(Network&&) noexcept = default;
Network& Network::operator=(Network&&) noexcept = default;

std::size_t Network::add_oscillator(const OscillatorParams& p, double x0, double v0) {
  validate(p);
  if (!std::isfinite(x0) || !std::isfinite(v0))
    refuse("oscillator network: the starting state must be finite");
  Impl& m = *impl_;
  m.osc.push_back(p);
  m.live.push_back(p);
  m.y.push_back(x0);
  m.y.push_back(v0);
  m.gamma.push_back(0);
  m.norm.push_back(1);
  m.drivers.push_back(0);
  m.reg.push_back(p.energy);
  m.pump.push_back(0);
  m.drop_driver();
  return m.osc.size() - 1;
}

std::size_t Network::add_link(std::size_t i, std::size_t j, LinkType type, double a_ij, double b_ij,
                              double a_ji, double b_ji) {
  Impl& m = *impl_;
  m.check_osc(i, "driven oscillator");
  m.check_osc(j, "source oscillator");
  if (i == j)
    refuse("oscillator network: a link must join two different oscillators (both are " + std::to_string(i) +
           ")");
  Link l;
  l.s.i = i;
  l.s.j = j;
  l.s.type = type;
  m.links.push_back(l);
  m.widths_stale = true;
  ++m.drivers[i];
  if (type != LinkType::forward) ++m.drivers[j];
  set_weights(m.links.size() - 1, a_ij, b_ij, a_ji, b_ji);
  return m.links.size() - 1;
}

std::size_t Network::add_adaptive_link(std::size_t i, std::size_t j, double phi_ij, LinkType type,
                                       const AdaptParams& p) {
  Impl& m = *impl_;
  validate(p);
  if (!std::isfinite(phi_ij)) refuse("oscillator network: the target phase difference must be finite");
  m.check_osc(i, "driven oscillator");
  m.check_osc(j, "source oscillator");
  if (p.interval < m.set.step * (1 - 1e-9))
    refuse("adaptive link: the sampling interval of " + num(p.interval) + " s is shorter than the step of " +
           num(m.set.step) + " s");
  if (p.epoch_updating) {
    if (p.epoch < p.interval * (1 - 1e-9))
      refuse("adaptive link: the epoch of " + num(p.epoch) + " s is shorter than the sampling interval of " +
             num(p.interval) + " s");
    for (std::size_t k : {i, j}) {
      const double period = m.osc[k].period();
      if (p.epoch > period * (1 + 1e-9))
        refuse("adaptive link: the epoch of " + num(p.epoch) + " s is longer than the period of " +
               num(period) + " s of oscillator " + std::to_string(k) +
               "; the seed requires at most one period");
    }
    if (p.epoch < m.set.step * (1 - 1e-9))
      refuse("adaptive link: the epoch of " + num(p.epoch) + " s is shorter than the step of " +
             num(m.set.step) + " s");
  }
  const std::size_t k = add_link(i, j, type, 0, 0);
  Link& l = m.links[k];
  l.s.adaptive = true;
  l.s.target = phi_ij;
  l.ap = p;
  if (p.rule == AdaptRule::phase) m.has_phase_rule = true;
  l.epoch_steps = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(p.epoch / m.set.step)));
  l.sample_steps =
      std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(p.interval / m.set.step)));
  return k;
}

void Network::set_target(std::size_t link, double phi_ij) {
  if (!std::isfinite(phi_ij)) refuse("oscillator network: the target phase difference must be finite");
  impl_->check_link(link).s.target = phi_ij;
}

void Network::set_weights(std::size_t link, double a_ij, double b_ij, double a_ji, double b_ji) {
  Link& l = impl_->check_link(link);
  if (!std::isfinite(a_ij) || !std::isfinite(b_ij) || !std::isfinite(a_ji) || !std::isfinite(b_ji))
    refuse("oscillator network: link weights must be finite");
  l.s.a_ij = a_ij;
  l.s.b_ij = b_ij;
  switch (l.s.type) {
    case LinkType::forward:
      l.s.a_ji = l.s.b_ji = 0;
      break;
    case LinkType::recurrent:
      l.s.a_ji = a_ji;
      l.s.b_ji = b_ji;
      break;
    case LinkType::tied:
      l.s.a_ji = -a_ij;
      l.s.b_ji = b_ij;
      break;
  }
  impl_->rhs_changed();
}

void Network::set_state(std::size_t i, double x, double v) {
  impl_->check_osc(i, "oscillator");
  if (!std::isfinite(x) || !std::isfinite(v)) refuse("oscillator network: the state must be finite");
  impl_->y[2 * i] = x;
  impl_->y[2 * i + 1] = v;
  impl_->rhs_changed();
}

void Network::set_learning(bool on) {
  impl_->learning = on;
}

bool Network::step() {
  Impl& m = *impl_;
  if (m.diverged) return false;
  if (m.osc.empty()) {
    ++m.n;
    return true;
  }
  m.ensure_driver();
  // times are whole multiples of the step so that a long run does not accumulate rounding
  double t = static_cast<double>(m.n) * m.set.step;
  const double t1 = static_cast<double>(m.n + 1) * m.set.step;
  const int status = gsl_odeiv2_driver_apply(m.drv, &t, t1, m.y.data());
  if (status != GSL_SUCCESS || !m.healthy()) {
    m.diverged = true;
    return false;
  }
  ++m.n;
  bool changed = false;
  if (m.set.amplitude_control > 0) changed |= m.regulate();
  if (m.learning) changed |= m.adapt();
  if (changed) m.rhs_changed();
  return true;
}

bool Network::advance(double dt) {
  Impl& m = *impl_;
  if (!(dt >= 0) || !std::isfinite(dt))
    refuse("oscillator network: advance(" + num(dt) + " s) needs a finite duration >= 0");
  const double asked = dt + m.carry;
  // a duration within 1e-9 steps of a whole number is that number, whatever its rounding in binary
  const double k = std::floor(asked / m.set.step + 0.5 + 1e-9);
  const auto steps = static_cast<std::uint64_t>(std::max(0.0, k));
  m.carry = asked - static_cast<double>(steps) * m.set.step;
  for (auto i = steps; i > 0; --i)
    if (!step()) return false;
  return true;
}

const NetworkSettings& Network::settings() const {
  return impl_->set;
}
double Network::time() const {
  return static_cast<double>(impl_->n) * impl_->set.step;
}
std::uint64_t Network::steps() const {
  return impl_->n;
}
bool Network::diverged() const {
  return impl_->diverged;
}
std::size_t Network::size() const {
  return impl_->osc.size();
}
std::size_t Network::link_count() const {
  return impl_->links.size();
}

const OscillatorParams& Network::params(std::size_t i) const {
  impl_->check_osc(i, "oscillator");
  return impl_->osc[i];
}
double Network::x(std::size_t i) const {
  impl_->check_osc(i, "oscillator");
  return impl_->y[2 * i];
}
double Network::v(std::size_t i) const {
  impl_->check_osc(i, "oscillator");
  return impl_->y[2 * i + 1];
}
double Network::amplitude(std::size_t i) const {
  return cpg::amplitude(params(i), x(i), v(i));
}
double Network::beta(std::size_t i) const {
  const double a0 = params(i).amplitude();
  return (amplitude(i) - a0) / a0;
}
double Network::energy(std::size_t i) const {
  impl_->check_osc(i, "oscillator");
  return impl_->live[i].energy;
}
double Network::angle(std::size_t i) const {
  return cpg::angle(params(i), x(i), v(i));
}
double Network::phase(std::size_t i) const {
  return wrap_angle(angle(i) - 2 * kPi * params(i).frequency() * time());
}
double Network::phase_difference(std::size_t i, std::size_t j) const {
  return wrap_cycles((angle(i) - angle(j)) / (2 * kPi));
}

double Network::coupling_sum(std::size_t i) const {
  impl_->check_osc(i, "oscillator");
  return impl_->coupling_of(i, impl_->y.data());
}

double Network::acceleration(std::size_t i) const {
  impl_->check_osc(i, "oscillator");
  const OscillatorParams& p = impl_->live[i];
  return tau_vdot(p, x(i), v(i), coupling_sum(i)) / (p.tau * p.tau);
}

LinkState Network::link(std::size_t k) const {
  impl_->check_link(k);
  if (impl_->has_phase_rule && impl_->widths_stale) impl_->loop_widths();
  return impl_->links[k].s;
}

double Network::phase_error(std::size_t k) const {
  const LinkState& l = impl_->check_link(k).s;
  if (!l.adaptive) return 0;
  return std::fabs(wrap_cycles(phase_difference(l.i, l.j) - l.target));
}

double Network::largest_weight() const {
  double w = 0;
  for (const Link& l : impl_->links)
    for (double x : {l.s.a_ij, l.s.b_ij, l.s.a_ji, l.s.b_ji}) w = std::max(w, std::fabs(x));
  return w;
}

double Network::worst_phase_error() const {
  double worst = 0;
  for (std::size_t k = 0; k < impl_->links.size(); ++k) worst = std::max(worst, phase_error(k));
  return worst;
}

std::uint64_t Network::state_hash() const {
  const Impl& m = *impl_;
  auto mix = [](std::uint64_t h, double d) {
    return fnv1a(std::string_view(reinterpret_cast<const char*>(&d), sizeof d), h);
  };
  std::uint64_t h = fnv1a("modloco-cpg-network");
  h = mix(h, time());
  for (double c : m.y) h = mix(h, c);
  for (const OscillatorParams& p : m.live) h = mix(h, p.energy);
  for (const Link& l : m.links) {
    for (double w : {l.s.a_ij, l.s.b_ij, l.s.a_ji, l.s.b_ji, l.s.target}) h = mix(h, w);
    for (int k = 0; k < 4; ++k) h = mix(mix(h, l.acc[k]), l.prev[k]);
    if (l.s.adaptive && l.ap.rule == AdaptRule::phase) h = mix(h, l.pump);
  }
  // the regulation's own state, apart from the live energy only with phase-rule links (so the seed rule's
  // hashes are those of before the feed-forward)
  if (m.has_phase_rule)
    for (double e : m.reg) h = mix(h, e);
  h = mix(h, m.carry);
  h = mix(h, m.learning ? 1.0 : 0.0);
  h = mix(h, m.diverged ? 1.0 : 0.0);
  // the step size RKF45 tries first; before the first step it is the output step
  h = mix(h, m.drv ? m.drv->h : m.set.step);
  return h;
}

}  // namespace modloco::cpg
