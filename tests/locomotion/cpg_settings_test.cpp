// Every cpg.* key reaches the oscillator network of locomotion (issue 17): the settings are built in one place
// (locomotion_cpg), and a key that did not reach them (as cpg.tied_backward_error did not before) fails here.
#include <gtest/gtest.h>

#include <string>
#include <tuple>

#include "locomotion/cpg_settings.hpp"
#include "modloco/config.hpp"

namespace modloco {
namespace {

auto fields(const LocomotionCpg& l) {
  const cpg::NetworkSettings& n = l.network;
  const cpg::AdaptParams& a = l.adapt;
  return std::tuple{n.step, n.abs_tol, n.rel_tol, n.amplitude_floor, n.max_amplitude, n.amplitude_control,
                    a.eta, a.interval, a.momentum, a.epoch_updating, a.epoch, a.amplitude_gain,
                    a.tied_backward_error, a.rule, l.alpha, l.link_type, l.feedback_yaw, l.feedback_pitch};
}

// a value of the key other than its default, inside its range
std::string other_value(const ParamInfo& p, const Scenario& s) {
  if (p.type == "bool") return get_param(s, p.key) == "true" ? "false" : "true";
  if (p.key == "cpg.adapt_rule") return get_param(s, p.key) == "seed" ? "phase" : "seed";
  if (p.type == "string") return get_param(s, p.key) == "a" ? "b" : "a";
  const double mid = (p.min + p.max) / 2;
  return std::to_string(std::stod(get_param(s, p.key)) == mid ? p.min : mid);
}

TEST(LocomotionCpg, EveryCpgKeyReachesTheLocomotionNetwork) {
  const double physics_step = 0.0005;
  const Scenario base;
  const auto reference = fields(locomotion_cpg(base.cpg, physics_step));
  int keys = 0;
  for (const ParamInfo& p : parameter_table()) {
    if (p.key.rfind("cpg.", 0) != 0) continue;
    ++keys;
    Scenario s = base;
    set_param(s, p.key, other_value(p, s), "test");
    const LocomotionCpg l = locomotion_cpg(s.cpg, physics_step);
    if (p.key == "cpg.step") {
      // locomotion's networks step with the physics (one network step per physics step), whatever cpg.step says
      EXPECT_EQ(fields(l), reference) << p.key;
      EXPECT_EQ(l.network.step, physics_step);
      continue;
    }
    EXPECT_NE(fields(l), reference) << p.key << " does not reach the locomotion network";
  }
  EXPECT_EQ(keys, 18);  // a new cpg.* key is tested here too
}

TEST(LocomotionCpg, TiedBackwardErrorIsCarried) {
  Scenario s;
  set_param(s, "cpg.tied_backward_error", "true", "test");
  EXPECT_TRUE(locomotion_cpg(s.cpg, 0.001).adapt.tied_backward_error);
}

// the phase rule of docs/oscillators.md section 9, selectable from a scenario (issue 19); the seed's by default
TEST(LocomotionCpg, AdaptRuleIsCarriedAndTheSeedsByDefault) {
  Scenario s;
  EXPECT_EQ(locomotion_cpg(s.cpg, 0.001).adapt.rule, cpg::AdaptRule::seed);
  set_param(s, "cpg.adapt_rule", "phase", "test");
  EXPECT_EQ(locomotion_cpg(s.cpg, 0.001).adapt.rule, cpg::AdaptRule::phase);
}

}  // namespace
}  // namespace modloco
