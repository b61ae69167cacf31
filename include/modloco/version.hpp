#pragma once
/// The program version, written into every result file.

namespace modloco {
/// "major.minor.patch"
const char* version();
}  // namespace modloco
