#include "modloco/version.hpp"

#include "modloco_version.hpp"

namespace modloco {
const char* version() { return MODLOCO_VERSION_STRING; }
}  // namespace modloco
