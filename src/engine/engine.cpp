// Which backend a world runs on (world.engine), the explosion rule both share, and the MuJoCo backend's absence
// from a build without it.
#include <cmath>
#include <stdexcept>

#include "engine/engine.hpp"

namespace modloco {

#if !MODLOCO_HAVE_MUJOCO
bool mujoco_available() { return false; }
std::unique_ptr<Engine> make_mujoco_engine(const Model&) {
  throw std::invalid_argument("world.engine: \"mujoco\" is not in this build (CMake option MODLOCO_MUJOCO, "
                              "Debian package libmujoco-dev)");
}
std::string mujoco_model_xml(const Engine&) { return {}; }
#else
bool mujoco_available() { return true; }
#endif

std::string unsound(const BodyState& s, const WorldParams& w) {
  bool finite = true;
  for (double x : {s.pose.pos[0], s.pose.pos[1], s.pose.pos[2], s.linvel[0], s.linvel[1], s.linvel[2], s.angvel[0],
                   s.angvel[1], s.angvel[2]})
    finite = finite && std::isfinite(x);
  if (!finite) return "non-finite position or velocity";
  if (norm(s.linvel) > w.explode_speed) return "speed above world.explode_speed";
  if (norm(s.angvel) > w.explode_spin) return "spin above world.explode_spin";
  return {};
}

std::unique_ptr<Engine> make_engine(const Model& model) {
  return model.engine == EngineKind::mujoco ? make_mujoco_engine(model) : make_ode_engine(model);
}

}  // namespace modloco
