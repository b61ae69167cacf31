// The physics of on-line learning: one World that is never reset, driven by harmonic oscillators whose parameters
// change at window boundaries through the seed's §4.2 blend, with the honesty checks of gait.cpp on every window.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "locomotion/honesty.hpp"
#include "modloco/learn.hpp"
#include "modloco/world_file.hpp"

namespace modloco {

const char* to_string(LearnMethod m) {
  switch (m) {
    case LearnMethod::spsa: return "spsa";
    case LearnMethod::random: return "random";
  }
  return "?";
}

LearnMethod parse_learn_method(const std::string& s) {
  if (s == "spsa") return LearnMethod::spsa;
  if (s == "random") return LearnMethod::random;
  throw std::invalid_argument("unknown learning method '" + s + "' (spsa or random)");
}

std::string LearnSettings::problem() const {
  auto bad = [](double v) { return !std::isfinite(v); };
  if (bad(window) || window <= 0) return "window: must be a positive time (s)";
  if (bad(reward_time) || reward_time <= 0) return "reward_time: must be a positive time (s)";
  if (bad(sigma) || sigma <= 0 || sigma >= 1) return "sigma: must be in (0, 1)";
  if (bad(gain) || gain <= 0) return "gain: must be positive";
  if (bad(perturbation) || perturbation <= 0 || perturbation >= 0.5) return "perturbation: must be in (0, 0.5)";
  if (bad(max_step) || max_step <= 0 || max_step >= 1) return "max_step: must be in (0, 1)";
  if (window_step_checks < 0 || window_step_checks > 6) return "window_step_checks: must be in 0..6";
  return {};
}

struct MovingGroup::Impl {
  Scenario s;
  Wiring wiring;
  std::vector<double> hold;  // the stood group's joint targets, the controller before the first window
  std::unique_ptr<World> world;
  std::optional<std::vector<double>> running;
  std::optional<Gait> running_gait;
  double z_rest = 0;    // settled height of the centre of mass, the rise is measured from it (m)
  std::optional<WorldState> loaded;  // the snapshot this group was made from, until its first window
  double airborne = 0;  // carried across windows, so a flight over a window boundary is not cut in two (s)

  Impl(const Scenario& base, const WorldState& group)
      : s(detail::moving_scenario(base)), wiring(wire_group(static_cast<int>(group.modules.size()), group.docks)) {
    for (const ModuleState& m : group.modules)
      for (int a = 0; a < 2; ++a) hold.push_back(m.target[a]);
  }

  Gait decode_genes(const std::vector<double>& genes) const {
    return decode(wiring, Encoding::harmonic, genes, s.locomotion, s.module.joint_limit - s.locomotion.angle_margin);
  }
  // the target of oscillator k at time t (s) under gait g, or holding without one
  double target(const std::optional<Gait>& g, std::size_t k, double t) const {
    if (!g) return hold[k];
    const OscGene& o = g->osc[k];
    return o.amplitude * std::sin(2 * kPi * g->frequency * t + o.phase) + o.x_ref;
  }
};

MovingGroup::MovingGroup(const Scenario& s, const WorldState& group) : impl_(std::make_unique<Impl>(s, group)) {
  impl_->world = std::make_unique<World>(impl_->s, group);
  const double dt = impl_->s.world.step;
  impl_->world->advance_to(static_cast<double>(std::llround(s.locomotion.settle / dt)) * dt);
  impl_->z_rest = impl_->world->centre_of_mass()[2];
}

MovingGroup::MovingGroup(const Scenario& s, const WorldState& group, const Snapshot& from)
    : impl_(std::make_unique<Impl>(s, group)) {
  impl_->world = std::make_unique<World>(impl_->s, from.world);
  impl_->loaded = from.world;
  if (from.running) impl_->running_gait = impl_->decode_genes(*from.running);
  impl_->running = from.running;
  impl_->z_rest = from.settled_height;
  impl_->airborne = from.airborne;
}

MovingGroup::~MovingGroup() = default;

namespace {
// blend from `from` to `to` over `blend_steps`, then `window_steps` more; the honesty measures into ev. Returns the
// horizontal distance from the blend's end to the last step. Oscillator time runs on from t0 (s), so that a re-run
// at a finer step drives the joints along the same curves.
template <class Target>
double simulate(World& w, double t0, std::uint64_t blend_steps, std::uint64_t window_steps, const Target& target,
                detail::HonestyMeter& meter, Evaluation& ev) {
  const double dt = w.scenario().world.step;
  Vec3 p0 = w.centre_of_mass();
  for (std::uint64_t i = 0; i < blend_steps + window_steps && !w.exploded(); ++i) {
    const double blend = blend_steps ? std::min(1.0, static_cast<double>(i + 1) / blend_steps) : 1.0;
    const double t = t0 + static_cast<double>(i + 1) * dt;  // the time at the end of the coming step
    for (int m = 0; m < w.module_count(); ++m)
      for (int a = 0; a < 2; ++a) w.set_joint_target(m, a, target(static_cast<std::size_t>(2 * m + a), t, blend));
    w.step();
    if (i + 1 == blend_steps) p0 = w.centre_of_mass();
    meter.observe(w, ev);
  }
  const Vec3 p1 = w.centre_of_mass();
  return std::hypot(p1[0] - p0[0], p1[1] - p0[1]);
}
}  // namespace

WindowResult MovingGroup::run_window(const std::vector<double>& genes, double window, double reward_time,
                                     int step_checks, double best) {
  Impl& g = *impl_;
  const LocomotionParams& L = g.s.locomotion;
  const std::optional<Gait> next = g.decode_genes(genes);
  // Every window starts from a World rebuilt from the state the last one left, through the world file text a
  // checkpoint holds: a World loaded mid-motion continues in the last bits unlike the one it was saved from
  // (measured on a moving group: the same distance to 6 digits, not to 17), so an unbroken run rebuilds exactly
  // where a resumed one must, and both take the very same steps.
  WorldState start;
  if (g.loaded) {
    start = std::move(*g.loaded);  // a world just loaded from a snapshot is not canonicalised again
    g.loaded.reset();
  } else {
    g.world->canonicalise();
    start = world_from_text(world_to_text(g.world->state(), ""), "the window's start");
  }
  g.world = std::make_unique<World>(g.s, start);
  const double t0 = static_cast<double>(start.steps) * g.s.world.step;
  auto target = [&](std::size_t k, double t, double blend) {
    return (1 - blend) * g.target(g.running_gait, k, t) + blend * g.target(next, k, t);
  };
  auto steps = [](double seconds, double dt) { return static_cast<std::uint64_t>(std::llround(seconds / dt)); };
  WindowResult r;
  const double airborne_start = g.airborne;
  detail::HonestyMeter meter{g.z_rest, airborne_start};
  const double dt = g.s.world.step;
  r.distance = simulate(*g.world, t0, steps(L.transition, dt), steps(window, dt), target, meter, r.measures);
  if (g.world->exploded()) {
    r.verdict = "exploded: " + g.world->explosion();
    r.restored = true;
    r.distance = 0;
    g.world = std::make_unique<World>(g.s, start);
    return r;
  }
  g.airborne = meter.airborne;
  if (!L.allow_artifacts) r.verdict = detail::honesty_verdict(r.measures, L);
  const double scale = reward_time / window;
  if (r.verdict.empty() && !L.allow_artifacts && r.distance * scale > L.half_step_min) {
    // the off-line step check (docs/locomotion.md, "step-dependent") on this window: the same start, the same
    // targets, at h/2, h/4, ...; each finer distance is compared with the full-step one. The group itself goes on
    // from the full-step world: the finer worlds are thrown away.
    Scenario fine = g.s;
    const int checks = r.distance * scale > best ? std::max(step_checks, L.step_checks) : step_checks;
    for (int k = 1; k <= checks; ++k) {
      fine.world.step /= 2;
      World shadow(fine, start);
      detail::HonestyMeter m{g.z_rest, airborne_start};
      Evaluation ev;
      const double d = simulate(shadow, t0, steps(L.transition, fine.world.step), steps(window, fine.world.step),
                                target, m, ev);
      const bool broken = shadow.exploded() || !detail::honesty_verdict(ev, L).empty();
      r.finer.push_back({fine.world.step, broken ? 0 : d});
      r.check_seconds += L.transition + window;
      const double change = ((broken ? 0 : d) - r.distance) / r.distance;
      if (broken || std::abs(change) > L.half_step_tolerance) {
        char buf[200];
        std::snprintf(buf, sizeof buf, "step-dependent: %.3f m at step %g s, %.3f m at step %g s (%+.0f %%)%s",
                      r.distance, g.s.world.step, broken ? 0 : d, fine.world.step, 100 * change,
                      broken ? ", rejected there" : "");
        r.verdict = buf;
        break;
      }
    }
  }
  r.reward = r.verdict.empty() ? r.distance * scale : 0;
  g.running = genes;
  g.running_gait = next;
  return r;
}

MovingGroup::Snapshot MovingGroup::snapshot() {
  if (impl_->loaded) return {*impl_->loaded, impl_->running, impl_->z_rest, impl_->airborne};
  impl_->world->canonicalise();
  return {impl_->world->state(), impl_->running, impl_->z_rest, impl_->airborne};
}
std::size_t MovingGroup::genes() const { return genome_size(impl_->wiring, Encoding::harmonic); }
const World& MovingGroup::world() const { return *impl_->world; }

}  // namespace modloco
