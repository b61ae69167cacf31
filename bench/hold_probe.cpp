// How well a dock and a braked module hold still (issue 22, items 1 and 2; docs/model.md, "Holding still").
// Prints one JSON line per run; a probe, not a test: the numbers are the measurement.
//
//   modloco_hold_probe --dock G [--time T] [--set key=value ...]
//       two legless modules docked long_rear to long_rear, module 0 pinned, gravity G m/s^2 along (0, 1, 1)/sqrt 2
//       (away from the ground, so nothing but the dock carries module 1): the load on the dock is about
//       0.024 kg * G * 0.03 m (module 1's mass at its centre of mass' lever), split between the dock's two axes.
//       Reports the dock's deflection (the rotation of module 1's long part relative to module 0's, from the pose
//       recorded when the dock formed) at a few times, its largest value and its mean rate over the last half.
//   modloco_hold_probe --brake 1 [--time T] [--set key=value ...]
//       one module on its wheels, mode 2 with both wheels commanded to 0 (braked), from rest on the ground after
//       a 1 s settle; reports how far its long part moved and turned (all of its rotation, and its heading alone), and
//       how far its wheels turned.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "modloco/config.hpp"
#include "modloco/world.hpp"

using namespace modloco;
using json = nlohmann::json;

namespace {

[[noreturn]] void usage() {
  std::fprintf(stderr,
               "usage: modloco_hold_probe --dock G [--time T] [--set key=value ...]\n"
               "       modloco_hold_probe --brake 1 [--time T] [--set key=value ...]\n");
  std::exit(2);
}

Quat conj(const Quat& q) { return {q[0], -q[1], -q[2], -q[3]}; }
Quat mul(const Quat& a, const Quat& b) {
  return {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3], a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
          a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1], a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
}
// rotation vector (axis times angle, rad) of a unit quaternion
Vec3 rotvec(Quat q) {
  if (q[0] < 0) q = {-q[0], -q[1], -q[2], -q[3]};
  const double s = std::sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (s < 1e-300) return {0, 0, 0};
  const double a = 2 * std::atan2(s, q[0]);
  return {a * q[1] / s, a * q[2] / s, a * q[3] / s};
}

// rotation of b relative to a now, against the relative rotation `rel0` (both in a's frame)
Vec3 deflection(const World& w, int a, Part pa, int b, Part pb, const Quat& rel0) {
  const Quat qa = w.body(a, pa).pose.q, qb = w.body(b, pb).pose.q;
  return rotvec(mul(mul(conj(qa), qb), conj(rel0)));
}

json dock_run(const Scenario& s, double g, double time) {
  World w(s);
  w.add_module(0, 0, 0, false, Mode::external);
  w.add_module(-0.1, 0, 0, false, Mode::external);
  w.attach(0, Face::long_rear, 1, Face::long_rear);
  w.pin(0);
  for (int m = 0; m < 2; ++m) w.set_passive(m, false);  // both joints hold zero
  const double c = g / std::sqrt(2.0);
  w.set_gravity({0, c, c});
  const Quat rel0 = w.docks().at(0).rel.q;
  json samples = json::object();
  double worst = 0, at_half = 0;
  Vec3 worst_v{0, 0, 0};
  const std::vector<double> marks = {0.1, 0.5, 1, 2, 5, 10, 20, 30, 60};
  std::size_t next = 0;
  while (w.time() < time - 1e-12 && !w.exploded()) {
    w.step();
    const Vec3 d = deflection(w, 0, Part::long_part, 1, Part::long_part, rel0);
    const double a = norm(d);
    if (a > worst) worst = a, worst_v = d;
    if (std::abs(w.time() - time / 2) < 0.5 * s.world.step) at_half = a;
    while (next < marks.size() && w.time() >= marks[next] - 1e-9) {
      if (marks[next] <= time) samples[std::to_string(marks[next])] = a;
      ++next;
    }
  }
  const Vec3 d = deflection(w, 0, Part::long_part, 1, Part::long_part, rel0);
  return {{"probe", "dock"},
          {"gravity", g},
          {"load_nm", 0.024 * g * 0.03},
          {"time", w.time()},
          {"deflection_end", norm(d)},
          {"deflection_end_xyz", {d[0], d[1], d[2]}},
          {"deflection_max", worst},
          {"deflection_max_xyz", {worst_v[0], worst_v[1], worst_v[2]}},
          {"rate_last_half", (norm(d) - at_half) / (time / 2)},
          {"samples", samples},
          {"exploded", w.exploded()}};
}

json brake_run(const Scenario& s, double time) {
  World w(s);
  w.add_module(0, 0, 0.3, true, Mode::external);
  for (int k = 0; k < 2; ++k) w.set_wheel_speed(0, k, 0);
  w.advance_to(1.0);  // settle onto wheels and skid
  const BodyState l0 = w.body(0, Part::long_part);
  const Quat wl0 = mul(conj(l0.pose.q), w.body(0, Part::wheel_left).pose.q);
  const double t0 = w.time();
  w.advance_to(t0 + time);
  const BodyState l1 = w.body(0, Part::long_part);
  const Quat wl1 = mul(conj(l1.pose.q), w.body(0, Part::wheel_left).pose.q);
  const Vec3 dp = l1.pose.pos - l0.pose.pos;
  const Vec3 h0 = rotate(l0.pose.q, {1, 0, 0}), h1 = rotate(l1.pose.q, {1, 0, 0});
  const double heading = std::remainder(std::atan2(h1[1], h1[0]) - std::atan2(h0[1], h0[0]), 2 * kPi);
  return {{"probe", "brake"},
          {"time", time},
          {"moved_m", std::hypot(dp[0], dp[1])},
          {"turned_rad", norm(rotvec(mul(l1.pose.q, conj(l0.pose.q))))},
          {"heading_rad", std::abs(heading)},
          {"wheel_turned_rad", norm(rotvec(mul(wl1, conj(wl0))))},
          {"exploded", w.exploded()}};
}

}  // namespace

int main(int argc, char** argv) {
  Scenario s;
  json sets = json::array();
  double dock_g = -1, time = 10;
  bool brake = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) usage();
    const std::string v = argv[++i];
    if (a == "--dock") dock_g = std::atof(v.c_str());
    else if (a == "--brake") brake = v != "0";
    else if (a == "--time") time = std::atof(v.c_str());
    else if (a == "--set") {
      const auto eq = v.find('=');
      if (eq == std::string::npos) usage();
      set_param(s, v.substr(0, eq), v.substr(eq + 1), "--set");
      sets.push_back(v);
    } else usage();
  }
  if ((dock_g < 0) == !brake) usage();
  json out = brake ? brake_run(s, time) : dock_run(s, dock_g, time);
  out["set"] = sets;
  out["solver"] = s.world.solver;
  std::printf("%s\n", out.dump().c_str());
  return 0;
}
