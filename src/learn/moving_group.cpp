// The physics of on-line learning: one World that is never reset, driven by harmonic oscillators whose parameters
// change at window boundaries through the seed's §4.2 blend, with the honesty checks of gait.cpp on every window.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>

#include "locomotion/cpg_settings.hpp"
#include "locomotion/feedback.hpp"
#include "locomotion/group_drive.hpp"
#include "locomotion/honesty.hpp"
#include "modloco/learn.hpp"
#include "modloco/model.hpp"
#include "modloco/rng.hpp"
#include "modloco/world_file.hpp"

namespace modloco {

namespace {
// each enum's names in the order of its enumerators: one list for to_string, the parser and its message
const std::vector<const char*> kMethodNames = {"spsa", "random"};
const std::vector<const char*> kVerifyNames = {"off", "best", "learner"};

const char* name_in(const std::vector<const char*>& names, int value) {
  return value >= 0 && static_cast<std::size_t>(value) < names.size() ? names[static_cast<std::size_t>(value)] : "?";
}

template <class E>
E parse_name(const std::vector<const char*>& names, const std::string& s, const char* what) {
  const int i = choice_index(names, s);
  if (i < 0)
    throw std::invalid_argument("unknown " + std::string(what) + " '" + s + "' (" + choice_list(names, false) + ")");
  return static_cast<E>(i);
}
}  // namespace

const char* to_string(LearnMethod m) { return name_in(kMethodNames, static_cast<int>(m)); }
LearnMethod parse_learn_method(const std::string& s) {
  return parse_name<LearnMethod>(kMethodNames, s, "learning method");
}

const char* to_string(LearnVerify v) { return name_in(kVerifyNames, static_cast<int>(v)); }
LearnVerify parse_learn_verify(const std::string& s) {
  return parse_name<LearnVerify>(kVerifyNames, s, "from-rest check");
}

namespace {
constexpr double kRoughCell = 0.04, kRoughSide = 0.02, kRoughJitter = 0.01;  // the rough field's grid (m)
// the boxes of the rough field a window builds: within this distance of the group's centre of mass at the
// window's start (m): 0.15 m of chain4's half length and 12 s at 0.05 m/s (1 m / 20 s)
constexpr double kRoughReach = 0.75;

std::string short_number(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

int parse_module(const std::string& text, const std::string& what) {
  int m = -1;
  const char* end = text.data() + text.size();
  const auto [stop, ec] = std::from_chars(text.data(), end, m);
  if (ec != std::errc() || stop != end || m < 0)
    throw std::invalid_argument(what + ": '" + text + "' is not a module number");
  return m;
}
double parse_value(const std::string& text, const std::string& what, double lo, double hi) {
  double v = std::nan("");
  const char* end = text.data() + text.size();
  const auto [stop, ec] = std::from_chars(text.data(), end, v);
  if (ec != std::errc() || stop != end || !(v > lo && v < hi))
    throw std::invalid_argument(what + ": '" + text + "' is not a number in (" + short_number(lo) + ", " +
                                short_number(hi) + ")");
  return v;
}
}  // namespace

Perturbation parse_perturbation(const std::string& text) {
  std::vector<std::string> f;
  for (std::size_t start = 0;;) {
    const std::size_t colon = text.find(':', start);
    f.push_back(text.substr(start, colon == std::string::npos ? std::string::npos : colon - start));
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  Perturbation p;
  const std::string& kind = f[0];
  auto arity = [&](std::size_t lo, std::size_t hi) {
    if (f.size() - 1 < lo || f.size() - 1 > hi)
      throw std::invalid_argument("'" + text + "': " + kind + " takes " + std::to_string(lo) +
                                  (hi > lo ? " or " + std::to_string(hi) : "") + " values after the kind");
  };
  if (kind == "freeze") {
    arity(1, 1);
    p.kind = Perturbation::Kind::freeze;
    p.module = parse_module(f[1], "freeze");
  } else if (kind == "slope") {
    arity(0, 1);
    p.kind = Perturbation::Kind::slope;
    p.value = f.size() > 1 ? parse_value(f[1], "slope (deg)", -45, 45) : 5;
  } else if (kind == "rough") {
    arity(0, 1);
    p.kind = Perturbation::Kind::rough;
    p.value = f.size() > 1 ? parse_value(f[1], "rough (the tallest box, m)", 0, 0.02) : 0.003;
  } else if (kind == "heavy") {
    arity(1, 2);
    p.kind = Perturbation::Kind::heavy;
    p.module = parse_module(f[1], "heavy");
    p.value = f.size() > 2 ? parse_value(f[2], "heavy (mass factor)", 0, 100) : 1.2;
  } else {
    throw std::invalid_argument("'" + text + "': unknown perturbation (freeze:M, slope[:DEG], rough[:H], heavy:M[:F])");
  }
  return p;
}

std::string to_string(const Perturbation& p) {
  auto num = [](double v) {
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", v);
    return std::string(b);
  };
  switch (p.kind) {
    case Perturbation::Kind::none: return "none";
    case Perturbation::Kind::freeze: return "freeze:" + std::to_string(p.module);
    case Perturbation::Kind::slope: return "slope:" + num(p.value);
    case Perturbation::Kind::rough: return "rough:" + num(p.value);
    case Perturbation::Kind::heavy: return "heavy:" + std::to_string(p.module) + ":" + num(p.value);
  }
  return "?";
}

std::vector<std::pair<Vec3, Vec3>> rough_field(const Perturbation& p, const Vec3& centre, double radius) {
  std::vector<std::pair<Vec3, Vec3>> boxes;
  const auto lo_i = static_cast<std::int64_t>(std::floor((centre[0] - radius) / kRoughCell));
  const auto hi_i = static_cast<std::int64_t>(std::floor((centre[0] + radius) / kRoughCell));
  const auto lo_j = static_cast<std::int64_t>(std::floor((centre[1] - radius) / kRoughCell));
  const auto hi_j = static_cast<std::int64_t>(std::floor((centre[1] + radius) / kRoughCell));
  for (std::int64_t i = lo_i; i <= hi_i; ++i)
    for (std::int64_t j = lo_j; j <= hi_j; ++j) {
      // the cell's own stream: (i, j) as two 32-bit halves of the index
      const std::uint64_t cell = (static_cast<std::uint64_t>(i + (std::int64_t{1} << 31)) << 32) |
                                 static_cast<std::uint64_t>(j + (std::int64_t{1} << 31));
      Rng r(derive_seed(p.seed, cell, "learn-rough"));
      const double h = p.value * (0.25 + 0.75 * r.uniform());
      const double x = (static_cast<double>(i) + 0.5) * kRoughCell + kRoughJitter * (2 * r.uniform() - 1);
      const double y = (static_cast<double>(j) + 0.5) * kRoughCell + kRoughJitter * (2 * r.uniform() - 1);
      if (std::hypot(x - centre[0], y - centre[1]) > radius) continue;
      if (std::hypot(x - p.clear_centre[0], y - p.clear_centre[1]) < p.clear_radius) continue;
      boxes.push_back({{x, y, h / 2}, {kRoughSide, kRoughSide, h}});
    }
  return boxes;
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
  if (bad(perturb_at) || perturb_at < 0) return "perturb_at: must be a time >= 0 (s)";
  if (remeasure < 0 || remeasure == 1) return "remeasure: must be 0 (never) or a number of windows >= 2";
  if (bad(start_amplitude) || start_amplitude < 0 || start_amplitude >= 1)
    return "start_amplitude: must be in [0, 1)";
  if (restart < 0) return "restart: must be 0 (never) or a number of windows >= 1";
  if (method != LearnMethod::random && remeasure != 0) return "remeasure: only for the random method";
  if (method != LearnMethod::random && restart != 0) return "restart: only for the random method";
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
  detail::PhaseFeedback feedback;
  // closed loop: each oscillator's phase moved by the feedback so far (rad), carried across windows and kept
  // through a blend (it belongs to the oscillator, not to a parameter set); empty in open loop
  std::vector<double> offset;
  Perturbation perturbation;

  // the perturbation's change of a World just built (none is saved in its world file)
  void apply(World& w) const {
    switch (perturbation.kind) {
      case Perturbation::Kind::slope: {
        const double a = perturbation.value * kPi / 180, g0 = s.world.gravity;
        w.set_gravity({g0 * std::sin(a), 0, -g0 * std::cos(a)});
        break;
      }
      case Perturbation::Kind::heavy: w.scale_module_mass(perturbation.module, perturbation.value); break;
      case Perturbation::Kind::rough:
        for (const auto& [c, size] : rough_field(perturbation, w.centre_of_mass(), kRoughReach))
          w.add_ground_box(c, size);
        break;
      default: break;
    }
  }

  Impl(const Scenario& base, const WorldState& group)
      : s(detail::moving_scenario(base)),
        wiring(wire_group(static_cast<int>(group.modules.size()), group.docks)),
        feedback(locomotion_cpg(s.cpg, s.world.step)) {
    for (const ModuleState& m : group.modules)
      for (int a = 0; a < 2; ++a) hold.push_back(m.target[a]);
    if (feedback.on()) offset.assign(hold.size(), 0.0);
  }

  Gait decode_genes(const std::vector<double>& genes) const {
    return decode(wiring, Encoding::harmonic, genes, s.locomotion, s.module.joint_limit - s.locomotion.angle_margin);
  }
  // the target of oscillator k at time t (s) under gait g, or holding without one
  double target(const std::optional<Gait>& g, std::size_t k, double t, const std::vector<double>& off) const {
    if (!g) return hold[k];
    if (perturbation.kind == Perturbation::Kind::freeze && static_cast<int>(k / 2) == perturbation.module)
      return perturbation.frozen[k % 2];
    const OscGene& o = g->osc[k];
    if (!off.empty()) return o.amplitude * std::sin(2 * kPi * g->frequency * t + o.phase + off[k]) + o.x_ref;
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
  impl_->perturbation = from.perturbation;
  impl_->world = std::make_unique<World>(impl_->s, from.world);
  impl_->apply(*impl_->world);
  impl_->loaded = from.world;
  if (from.running) impl_->running_gait = impl_->decode_genes(*from.running);
  impl_->running = from.running;
  impl_->z_rest = from.settled_height;
  impl_->airborne = from.airborne;
  if (impl_->feedback.on()) {
    if (from.phase_offsets.size() != impl_->hold.size())
      throw std::invalid_argument("the snapshot has " + std::to_string(from.phase_offsets.size()) +
                                  " phase offsets, the closed loop of this group needs " +
                                  std::to_string(impl_->hold.size()));
    impl_->offset = from.phase_offsets;
  }
}

MovingGroup::~MovingGroup() = default;

namespace {
// blend from `from` to `to` over `blend_steps`, then `window_steps` more; the honesty measures into ev. Returns the
// horizontal distance from the blend's end to the last step. Oscillator time runs on from t0 (s), so that a re-run
// at a finer step drives the joints along the same curves. `feed(t)` moves the closed loop's phases at the start
// of each step (t: the time then, s).
template <class Target, class Feed>
double simulate(World& w, double t0, std::uint64_t blend_steps, std::uint64_t window_steps, const Target& target,
                const Feed& feed, detail::HonestyMeter& meter, Evaluation& ev, GaitObserver* watch = nullptr) {
  const double dt = w.scenario().world.step;
  Vec3 p0 = w.centre_of_mass();
  double blend = 0, t = t0;
  const auto drive = std::make_shared<detail::GroupDrive>(
      [&](std::uint64_t i) {
        blend = blend_steps ? std::min(1.0, static_cast<double>(i + 1) / blend_steps) : 1.0;
        feed(t0 + static_cast<double>(i) * dt);
        t = t0 + static_cast<double>(i + 1) * dt;  // the time at the end of the coming step
        return true;
      },
      [&](std::size_t k) { return target(k, t, blend); });
  for (int m = 0; m < w.module_count(); ++m) w.set_controller(m, drive);
  if (watch) watch->begin(w);
  for (std::uint64_t i = 0; i < blend_steps + window_steps && !w.exploded(); ++i) {
    w.step();
    if (watch) watch->step(w);
    if (i + 1 == blend_steps) p0 = w.centre_of_mass();
    meter.observe(w, ev);
  }
  for (int m = 0; m < w.module_count(); ++m) w.set_controller(m, nullptr);
  if (watch) watch->end(w);
  const Vec3 p1 = w.centre_of_mass();
  return std::hypot(p1[0] - p0[0], p1[1] - p0[1]);
}
}  // namespace

WindowResult MovingGroup::run_window(const std::vector<double>& genes, double window, double reward_time,
                                     int step_checks, double best, GaitObserver* watch) {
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
  g.apply(*g.world);
  const double t0 = static_cast<double>(start.steps) * g.s.world.step;
  // the phase offsets the window's run moves (the shadow re-runs each start from the window's own)
  const std::vector<double> offset_start = g.offset;
  std::vector<double> offset;
  auto target = [&](std::size_t k, double t, double blend) {
    return (1 - blend) * g.target(g.running_gait, k, t, offset) + blend * g.target(next, k, t, offset);
  };
  // the feedback reads the phase of the parameter set being blended in (holding still: no phase, no feedback)
  auto feed_in = [&](const World& w, double step) {
    return [&w, &g, &next, &offset, step](double t) {
      if (offset.empty() || !next) return;
      for (std::size_t k = 0; k < offset.size(); ++k)
        offset[k] +=
            step * g.feedback.rate(w, k, 2 * kPi * next->frequency * t + next->osc[k].phase + offset[k]);
    };
  };
  auto steps = [](double seconds, double dt) { return static_cast<std::uint64_t>(std::llround(seconds / dt)); };
  WindowResult r;
  const double airborne_start = g.airborne;
  detail::HonestyMeter meter{g.z_rest, airborne_start};
  const double dt = g.s.world.step;
  offset = offset_start;
  r.distance =
      simulate(*g.world, t0, steps(L.transition, dt), steps(window, dt), target, feed_in(*g.world, dt), meter,
               r.measures, watch);
  const std::vector<double> offset_end = offset;
  if (g.world->exploded()) {
    r.verdict = "exploded: " + g.world->explosion();
    r.restored = true;
    r.distance = 0;
    g.world = std::make_unique<World>(g.s, start);
    g.apply(*g.world);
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
      fine = finer_step(fine);
      World shadow(fine, start);
      g.apply(shadow);
      detail::HonestyMeter m{g.z_rest, airborne_start};
      Evaluation ev;
      offset = offset_start;
      const double d = simulate(shadow, t0, steps(L.transition, fine.world.step), steps(window, fine.world.step),
                                target, feed_in(shadow, fine.world.step), m, ev);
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
  g.offset = offset_end;
  g.running = genes;
  g.running_gait = next;
  return r;
}

MovingGroup::Snapshot MovingGroup::snapshot() {
  if (impl_->loaded)
    return {*impl_->loaded, impl_->running, impl_->z_rest, impl_->airborne, impl_->offset, impl_->perturbation};
  impl_->world->canonicalise();
  return {impl_->world->state(), impl_->running, impl_->z_rest, impl_->airborne, impl_->offset, impl_->perturbation};
}

void MovingGroup::perturb(Perturbation p) {
  Impl& g = *impl_;
  if (g.perturbation.kind != Perturbation::Kind::none)
    throw std::invalid_argument("perturb: the world was changed already (" + to_string(g.perturbation) + ")");
  const int n = g.world->module_count();
  const bool per_module = p.kind == Perturbation::Kind::freeze || p.kind == Perturbation::Kind::heavy;
  if (per_module && (p.module < 0 || p.module >= n))
    throw std::invalid_argument("perturb: " + to_string(p) + " names module " + std::to_string(p.module) +
                                ", the group has 0.." + std::to_string(n - 1));
  if (p.kind == Perturbation::Kind::rough && g.s.world.model != "reference")
    throw std::invalid_argument("perturb: rough ground needs world.model = \"reference\"");
  // what the change finds is read from the state a checkpoint holds, so that a resumed run finds the same
  const WorldState now = g.loaded ? *g.loaded : g.world->state();
  if (p.kind == Perturbation::Kind::freeze) p.frozen = now.modules[static_cast<std::size_t>(p.module)].target;
  if (p.kind == Perturbation::Kind::rough) {
    // the field starts around the group: none of its boxes where a module lies now
    const World probe(g.s, now);
    p.clear_centre = probe.centre_of_mass();
    p.clear_radius = 0;
    for (int m = 0; m < n; ++m)
      for (Part part : {Part::long_part, Part::short_part}) {
        const Vec3 c = probe.body(m, part).pose.pos;
        p.clear_radius = std::max(p.clear_radius, std::hypot(c[0] - p.clear_centre[0], c[1] - p.clear_centre[1]));
      }
    p.clear_radius += g.s.module.long_length + kRoughSide;
  }
  g.perturbation = p;  // every window builds its World afresh: the next one is the first to get the change
}
std::size_t MovingGroup::genes() const { return genome_size(impl_->wiring, Encoding::harmonic); }
const World& MovingGroup::world() const { return *impl_->world; }

}  // namespace modloco
