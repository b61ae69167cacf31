// The locomotion network's settings from the cpg.* keys, every field in one place.
#include "locomotion/cpg_settings.hpp"

namespace modloco {

LocomotionCpg locomotion_cpg(const CpgParams& c, double step) {
  LocomotionCpg l;
  l.network.step = step;
  l.network.abs_tol = c.abs_tol;
  l.network.rel_tol = c.rel_tol;
  l.network.amplitude_floor = c.amplitude_floor;
  l.network.max_amplitude = c.max_amplitude;
  l.network.amplitude_control = c.amplitude_control;
  l.adapt.eta = c.eta;
  l.adapt.interval = c.interval;
  l.adapt.momentum = c.momentum;
  l.adapt.epoch_updating = c.epoch_updating;
  l.adapt.epoch = c.epoch;
  l.adapt.amplitude_gain = c.amplitude_gain;
  l.adapt.tied_backward_error = c.tied_backward_error;
  l.adapt.rule = cpg::parse_adapt_rule(c.adapt_rule);  // validate(Scenario) has refused any other text
  l.alpha = c.alpha;
  l.link_type = c.link_type;
  l.feedback_yaw = c.feedback_yaw;
  l.feedback_pitch = c.feedback_pitch;
  return l;
}

}  // namespace modloco
