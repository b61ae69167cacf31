// Which backend a world runs on (world.engine), and the MuJoCo one's absence from a build without it.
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

std::unique_ptr<Engine> make_engine(const Model& model) {
  return model.engine == EngineKind::mujoco ? make_mujoco_engine(model) : make_ode_engine(model);
}

}  // namespace modloco
