// Gaits of assembled groups: wiring, the seed's three encodings, and the evaluation with its honesty checks.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>

#include "modloco/cpg/network.hpp"
#include "locomotion/cpg_settings.hpp"
#include "locomotion/feedback.hpp"
#include "locomotion/group_drive.hpp"
#include "modloco/cpg/oscillator.hpp"
#include "modloco/locomotion.hpp"
#include "modloco/model.hpp"
#include "locomotion/honesty.hpp"

namespace modloco {

const char* to_string(Encoding e) {
  switch (e) {
    case Encoding::network: return "network";
    case Encoding::phase: return "phase";
    case Encoding::harmonic: return "harmonic";
  }
  return "?";
}

Encoding parse_encoding(const std::string& s) {
  if (s == "network" || s == "a") return Encoding::network;
  if (s == "phase" || s == "b") return Encoding::phase;
  if (s == "harmonic" || s == "c") return Encoding::harmonic;
  throw std::invalid_argument("unknown encoding '" + s + "' (network, phase or harmonic)");
}

Wiring wire_group(int modules, const std::vector<Dock>& docks) {
  Wiring w;
  w.modules = modules;
  w.neighbours.assign(static_cast<std::size_t>(2 * modules), {});
  auto couple = [&](int i, int j) {
    w.neighbours[i].push_back(j);
    w.neighbours[j].push_back(i);
  };
  for (int m = 0; m < modules; ++m) {
    couple(2 * m, 2 * m + 1);
    w.pairs.emplace_back(2 * m, 2 * m + 1);
    for (const Dock& d : docks) {
      if (d.a.module != m) continue;  // each dock once, with its lower module
      if (d.b.module < 0 || d.b.module >= modules || d.b.module == m)
        throw std::invalid_argument("wire_group: a dock names a module outside the group");
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 2; ++j) {
          couple(2 * m + i, 2 * d.b.module + j);
          w.pairs.emplace_back(2 * m + i, 2 * d.b.module + j);
        }
    }
  }
  for (auto& n : w.neighbours) std::sort(n.begin(), n.end());
  return w;
}

std::vector<std::pair<int, int>> spanning_tree(const Wiring& w) {
  // union-find over the oscillators; a module's own pair always joins two trees, since it comes first per module
  std::vector<int> root(w.neighbours.size());
  for (std::size_t k = 0; k < root.size(); ++k) root[k] = static_cast<int>(k);
  auto find = [&](int k) {
    while (root[k] != k) k = root[k] = root[root[k]];
    return k;
  };
  std::vector<std::pair<int, int>> tree;
  for (const auto& [i, j] : w.pairs) {
    const bool own = i / 2 == j / 2;
    if (!own && (i % 2 == 0 || j % 2 == 0)) continue;  // a dock's yaw links: the pitch link carries the dock
    const int a = find(i), b = find(j);
    if (a == b) continue;
    root[a] = b;
    tree.emplace_back(i, j);
  }
  return tree;
}

namespace {
// the links whose targets a phase genome holds, in gene order
std::vector<std::pair<int, int>> phase_links(const Wiring& w, PhaseGenome layout) {
  return layout == PhaseGenome::tree ? spanning_tree(w) : w.pairs;
}

// genes of module m under encoding e
std::size_t module_genes(const Wiring& w, Encoding e, PhaseGenome layout, const std::vector<std::pair<int, int>>& links,
                         int m) {
  switch (e) {
    case Encoding::network:
      return 4 + 2 * (w.neighbours[2 * m].size() + w.neighbours[2 * m + 1].size());
    case Encoding::phase: {
      if (layout == PhaseGenome::per_oscillator) return 6;  // E, x~ and theta of each oscillator
      std::size_t owned = 0;  // links listed under module m: its intra pair and those of the docks it leads
      for (const auto& [i, j] : links) owned += i / 2 == m;
      return 4 + owned;
    }
    case Encoding::harmonic: return 6;
  }
  return 0;
}
}  // namespace

std::size_t genome_size(const Wiring& w, Encoding e, PhaseGenome layout) {
  return genome_blocks(w, e, layout).back();
}

std::vector<std::size_t> genome_blocks(const Wiring& w, Encoding e, PhaseGenome layout) {
  const auto links = e == Encoding::phase ? phase_links(w, layout) : std::vector<std::pair<int, int>>{};
  std::vector<std::size_t> b{0};
  for (int m = 0; m < w.modules; ++m) b.push_back(b.back() + module_genes(w, e, layout, links, m));
  return b;
}

Gait decode(const Wiring& w, Encoding e, const std::vector<double>& genes, const LocomotionParams& p,
            double joint_limit) {
  const PhaseGenome layout = parse_phase_genome(p.phase_genome);
  if (genes.size() != genome_size(w, e, layout))
    throw std::invalid_argument("decode: " + std::to_string(genes.size()) + " genes, the " + to_string(e) +
                                " encoding of this group has " + std::to_string(genome_size(w, e, layout)));
  Gait g;
  g.encoding = e;
  g.frequency = p.frequency;
  const std::size_t n_osc = w.neighbours.size();
  g.osc.resize(n_osc);
  if (e == Encoding::network) g.coupling.resize(n_osc);
  std::size_t k = 0;
  auto next = [&] {
    const double x = genes[k++];
    return std::isfinite(x) ? std::clamp(x, 0.0, 1.0) : 0.5;
  };
  const double x_ref_max = kPi / 4;
  auto reference = [&] { return -x_ref_max + 2 * x_ref_max * next(); };
  // 0 < sqrt(E) <= limit - |x~|: the smallest amplitude is 1 % of the room left, so E is never 0
  auto room = [&](double x_ref) { return std::max(0.0, joint_limit - std::abs(x_ref)); };
  if (e == Encoding::phase) g.phase_links = phase_links(w, layout);
  std::vector<double> theta;  // per_oscillator: each oscillator's phase (cycles)
  for (int m = 0; m < w.modules; ++m) {
    for (int o = 2 * m; o < 2 * m + 2; ++o) {
      OscGene& og = g.osc[o];
      if (e == Encoding::harmonic) {
        const double ga = next(), gp = next();
        og.x_ref = reference();
        og.amplitude = ga * room(og.x_ref);
        og.phase = 2 * kPi * gp;
        continue;
      }
      const double ge = next();
      og.x_ref = reference();
      const double a = (0.01 + 0.99 * ge) * room(og.x_ref);
      og.energy = a * a;
      if (e == Encoding::network)
        for (std::size_t j = 0; j < w.neighbours[o].size(); ++j) {
          const double ga = next(), gb = next();
          g.coupling[o].emplace_back(-2 + 4 * ga, -2 + 4 * gb);
        }
      if (e == Encoding::phase && layout == PhaseGenome::per_oscillator) theta.push_back(next());
    }
    if (e == Encoding::phase && layout != PhaseGenome::per_oscillator)
      for (const auto& [i, j] : g.phase_links)
        if (i / 2 == m) g.phase_target.push_back(next() - 0.5);
  }
  // differences of one phase per oscillator: around any loop they add up to a whole number of cycles
  if (e == Encoding::phase && layout == PhaseGenome::per_oscillator)
    for (const auto& [i, j] : g.phase_links) {
      const double d = theta[i] - theta[j];
      g.phase_target.push_back(d - std::floor(d + 0.5));
    }
  return g;
}

namespace {

// the oscillators of a gait, one step per physics step
class Drive {
 public:
  Drive(const Scenario& s, const Wiring& w, const Gait& g, double step)
      : gait_(g), step_(step), feedback_(locomotion_cpg(s.cpg, step)), offset_(g.osc.size(), 0.0) {
    if (g.encoding == Encoding::harmonic) return;
    const LocomotionCpg c = locomotion_cpg(s.cpg, step);
    net_.emplace(c.network);
    for (const OscGene& o : g.osc) {
      const auto p = cpg::OscillatorParams::from(g.frequency, std::sqrt(o.energy), c.alpha, o.x_ref);
      net_->add_oscillator(p, o.x_ref + s.locomotion.init_offset * std::sqrt(o.energy), 0);
    }
    if (g.encoding == Encoding::network) {
      for (std::size_t i = 0; i < w.neighbours.size(); ++i)
        for (std::size_t j = 0; j < w.neighbours[i].size(); ++j)
          net_->add_link(i, static_cast<std::size_t>(w.neighbours[i][j]), cpg::LinkType::forward,
                         g.coupling[i][j].first, g.coupling[i][j].second);
    } else {
      const cpg::LinkType type = cpg::parse_link_type(c.link_type);
      for (std::size_t k = 0; k < g.phase_links.size(); ++k)
        net_->add_adaptive_link(static_cast<std::size_t>(g.phase_links[k].first),
                                static_cast<std::size_t>(g.phase_links[k].second), g.phase_target[k], type, c.adapt);
    }
  }

  // the sensory feedback of the last physics step into every oscillator's phase (feedback.hpp), before step().
  // Eq 4.1 keeps its phase offset apart; an Eq 3.5 oscillator's state is turned on its cycle by the same angle
  // (x - x~, v) = A (sin, cos)(theta + d): the feedback term added to dtheta/dt, split off the network's step.
  void feed(const World& w) {
    if (!feedback_.on()) return;
    for (std::size_t k = 0; k < size(); ++k) {
      if (!net_) {
        const double t = static_cast<double>(steps_) * step_;
        offset_[k] += step_ * feedback_.rate(w, k, 2 * kPi * gait_.frequency * t + gait_.osc[k].phase + offset_[k]);
        continue;
      }
      const double d = step_ * feedback_.rate(w, k, net_->angle(k));
      if (d == 0) continue;
      const double a = net_->amplitude(k), theta = net_->angle(k) + d;
      net_->set_state(k, net_->params(k).x_ref + a * std::sin(theta), a * std::cos(theta));
    }
  }

  // one step; false when the network diverged
  bool step() {
    ++steps_;
    return net_ ? net_->step() : true;
  }
  double x(std::size_t k) const {
    if (net_) return net_->x(k);
    const OscGene& o = gait_.osc[k];
    const double t = static_cast<double>(steps_) * step_;
    if (feedback_.on()) return o.amplitude * std::sin(2 * kPi * gait_.frequency * t + o.phase + offset_[k]) + o.x_ref;
    return o.amplitude * std::sin(2 * kPi * gait_.frequency * t + o.phase) + o.x_ref;
  }
  std::size_t size() const { return gait_.osc.size(); }
  // network encodings: oscillator k's amplitude against the one its genes asked for, A_k / sqrt(E_k)
  double growth(std::size_t k) const { return net_ ? net_->amplitude(k) / std::sqrt(gait_.osc[k].energy) : 1; }
  // phase encoding: the largest distance of an adaptive link from its target phase difference (cycles)
  double phase_error() const {
    double worst = 0;
    if (!net_) return worst;
    for (std::size_t k = 0; k < net_->link_count(); ++k) {
      const cpg::LinkState l = net_->link(k);
      if (l.adaptive)
        worst = std::max(worst, std::abs(cpg::wrap_cycles(net_->phase_difference(l.i, l.j) - l.target)));
    }
    return worst;
  }

 private:
  const Gait& gait_;
  double step_;
  std::uint64_t steps_ = 0;
  detail::PhaseFeedback feedback_;
  std::vector<double> offset_;  // Eq 4.1: each oscillator's phase moved by the feedback so far (rad)
  std::optional<cpg::Network> net_;
};

// check_above: the finer-step re-runs only for a distance above it (and above half_step_min)
Evaluation run_once(const Scenario& base, const WorldState& group, const Gait& gait, bool check_steps,
                    GaitObserver* observer, double check_above = -std::numeric_limits<double>::infinity()) {
  Evaluation ev;
  const LocomotionParams& L = base.locomotion;
  const Scenario s = detail::moving_scenario(base);
  const double dt = s.world.step;
  const Wiring wiring = wire_group(static_cast<int>(group.modules.size()), group.docks);
  if (gait.osc.size() != wiring.neighbours.size())
    throw std::invalid_argument("evaluate_gait: the gait has " + std::to_string(gait.osc.size()) +
                                " oscillators, the group needs " + std::to_string(wiring.neighbours.size()));
  if (gait.encoding == Encoding::phase && gait.phase_target.size() != gait.phase_links.size())
    throw std::invalid_argument("evaluate_gait: the gait has " + std::to_string(gait.phase_target.size()) +
                                " phase targets for " + std::to_string(gait.phase_links.size()) + " adaptive links");
  Drive drive(s, wiring, gait, dt);
  const double limit = s.module.joint_limit;

  // the pre-test: Eq 3.5 networks alone
  if (gait.encoding != Encoding::harmonic && L.pretest_cycles > 0) {
    const auto n = static_cast<std::uint64_t>(std::llround(L.pretest_cycles / gait.frequency / dt));
    double peak = 0, growth = 0;
    std::size_t worst_osc = 0;
    for (std::uint64_t i = 0; i < n; ++i) {
      if (!drive.step()) {
        ev.rejected = true;
        ev.reason = "diverged";
        ev.sim_seconds = static_cast<double>(i + 1) * dt;
        return ev;
      }
      if (2 * i >= n)
        for (std::size_t k = 0; k < drive.size(); ++k) {
          if (std::abs(drive.x(k)) > peak) {
            peak = std::abs(drive.x(k));
            worst_osc = k;
          }
          growth = std::max(growth, drive.growth(k));
        }
    }
    ev.sim_seconds += static_cast<double>(n) * dt;
    ev.pretest_peak = peak;
    ev.pretest_growth = growth;
    if (gait.encoding == Encoding::phase) ev.pretest_phase_error = drive.phase_error();
    if (ev.pretest_peak > limit + L.saturation_margin) {
      char why[200];
      std::snprintf(why, sizeof why,
                    "saturated: oscillator %zu reached %.3f rad in the pre-test's second half (joint limit %.3f + "
                    "locomotion.saturation_margin %.3f)",
                    worst_osc, ev.pretest_peak, limit, L.saturation_margin);
      ev.rejected = true;
      ev.reason = why;
      return ev;
    }
  }

  World w(s, group);
  std::vector<double> hold(drive.size());
  for (int m = 0; m < w.module_count(); ++m)
    for (int a = 0; a < 2; ++a) hold[2 * m + a] = group.modules[m].target[a];
  const auto settle_steps = static_cast<std::uint64_t>(std::llround(L.settle / dt));
  const auto blend_steps = static_cast<std::uint64_t>(std::llround(L.transition / dt));
  const auto eval_steps = static_cast<std::uint64_t>(std::llround(L.eval_time / dt));
  if (observer) {
    observer->begin(w);
    // World::advance_to, one step at a time
    const auto target = static_cast<std::uint64_t>(std::llround(static_cast<double>(settle_steps) * dt / dt));
    while (w.steps() < target && !w.exploded()) {
      w.step();
      observer->step(w);
    }
  } else {
    w.advance_to(static_cast<double>(settle_steps) * dt);
  }
  detail::HonestyMeter meter{w.centre_of_mass()[2]};
  Vec3 p0{0, 0, 0};
  double blend = 0;
  const auto drive_ctl = std::make_shared<detail::GroupDrive>(
      [&](std::uint64_t i) {
        drive.feed(w);
        if (!drive.step()) return false;
        blend = blend_steps ? std::min(1.0, static_cast<double>(i + 1) / blend_steps) : 1.0;
        return true;
      },
      [&](std::size_t k) { return (1 - blend) * hold[k] + blend * drive.x(k); });
  for (int m = 0; m < w.module_count(); ++m) w.set_controller(m, drive_ctl);
  // locomotion.stop_on_reject: the measures only grow, so a check that has fired stays fired to the end
  const bool stop_on_reject = L.stop_on_reject && !L.allow_artifacts;
  std::string stop_reason;  // the verdict of the check that ended the run there
  for (std::uint64_t i = 0; i < blend_steps + eval_steps && !w.exploded(); ++i) {
    w.step();
    if (drive_ctl->diverged()) {
      ev.rejected = true;
      ev.reason = "diverged";
      break;
    }
    if (observer) observer->step(w);
    if (i + 1 == blend_steps) p0 = w.centre_of_mass();
    meter.observe(w, ev);  // the honesty measures, over the transition and the evaluation
    // an explosion in this very step is the reason, as it is for a run to the end
    if (stop_on_reject && !w.exploded()) {
      stop_reason = detail::honesty_verdict(ev, L);  // empty while every check passes (no text is written then)
      if (!stop_reason.empty()) {
        ev.stopped_early = i + 1 < blend_steps + eval_steps;
        break;
      }
    }
  }
  if (observer) observer->end(w);
  // a diverged network is found during the step it diverged in, which the World then finished with the commands
  // left as they were: that step is not counted, as the evaluation ended before it
  ev.sim_seconds += drive_ctl->diverged() ? static_cast<double>(w.steps() - 1) * w.model().step : w.time();
  if (blend_steps == 0) p0 = w.centre_of_mass();  // (unreachable with a transition; kept for transition = 0)
  if (!drive_ctl->diverged() && w.exploded()) {
    ev.rejected = true;
    ev.reason = "exploded: " + w.explosion();
  }
  if (ev.rejected) return ev;
  if (ev.stopped_early) {  // fitness 0 whatever followed; the distance was not measured
    ev.rejected = true;
    ev.reason = stop_reason;
    return ev;
  }
  const Vec3 p1 = w.centre_of_mass();
  ev.distance = std::hypot(p1[0] - p0[0], p1[1] - p0[1]);
  ev.fitness = ev.distance;
  if (L.allow_artifacts) return ev;

  auto reject = [&](const std::string& why) {
    ev.rejected = true;
    ev.reason = why;
    ev.fitness = 0;
  };
  char buf[400];
  if (const std::string why = detail::honesty_verdict(ev, L); !why.empty()) {
    reject(why);
  } else if (check_steps && ev.distance > L.half_step_min && L.step_checks > 0 && !(ev.distance > check_above)) {
    ev.step_check_skipped = true;  // it cannot become the best: its full-step distance stands
  } else if (check_steps && ev.distance > L.half_step_min) {
    // a physical gait does not depend on the step: re-run at h/2, h/4, ... and compare each with the distance the
    // optimiser sees. Each finer run is compared with the full-step one, not with its neighbour, so a distance
    // that drifts a little at every halving cannot pass by small steps (docs/locomotion.md, "step-dependent").
    Scenario fine = base;
    for (int k = 1; k <= L.step_checks; ++k) {
      fine = finer_step(fine);
      const Evaluation again = run_once(fine, group, gait, false, nullptr);
      ev.sim_seconds += again.sim_seconds;
      const double d = again.rejected ? 0 : again.distance;
      ev.finer_runs.push_back({fine.world.step, d});
      const double change = (d - ev.distance) / ev.distance;
      if (again.rejected || std::abs(change) > L.half_step_tolerance) {
        std::snprintf(buf, sizeof buf, "step-dependent: %.3f m at step %g s, %.3f m at step %g s (%+.0f %%)%s%s",
                      ev.distance, base.world.step, d, fine.world.step, 100 * change,
                      again.rejected ? ", rejected: " : "", again.rejected ? again.reason.c_str() : "");
        reject(buf);
        break;
      }
    }
  }
  return ev;
}

}  // namespace

Evaluation evaluate_gait(const Scenario& s, const WorldState& group, const Gait& gait, GaitObserver* observer) {
  return run_once(s, group, gait, true, observer);
}

Evaluation evaluate_genes(const Scenario& s, const WorldState& group, Encoding e, const std::vector<double>& genes,
                          GaitObserver* observer) {
  const Wiring w = wire_group(static_cast<int>(group.modules.size()), group.docks);
  return evaluate_gait(s, group, decode(w, e, genes, s.locomotion, s.module.joint_limit - s.locomotion.angle_margin),
                       observer);
}

Evaluation evaluate_genes_for_best(const Scenario& s, const WorldState& group, Encoding e,
                                   const std::vector<double>& genes, double best) {
  const Wiring w = wire_group(static_cast<int>(group.modules.size()), group.docks);
  return run_once(s, group, decode(w, e, genes, s.locomotion, s.module.joint_limit - s.locomotion.angle_margin), true,
                  nullptr, best);
}

}  // namespace modloco
