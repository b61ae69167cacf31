#pragma once
// A check of TOML text before toml++ parses it. toml++ 3.3.0 (Debian 12) reaches __builtin_unreachable, which
// is undefined behaviour, in its whitespace test for many non-ASCII characters (e.g. "é = 1": found by the
// config fuzzer, docs/hardening.md). TOML allows non-ASCII only inside strings and comments, so such a
// character anywhere else is refused here, with its line, and toml++ never sees it.
#include <filesystem>
#include <string>
#include <string_view>

namespace modloco::detail {

/// throws ConfigError(source, line, "", ...) for a non-ASCII byte outside TOML strings and comments
void refuse_non_ascii_outside_strings(std::string_view text, const std::string& source);

/// the text of a scenario or sweep file; throws ConfigError(file, 0, "", ...) for a directory, a missing or
/// unreadable file, a pipe or a device, and a file beyond kMaxTomlBytes
std::string read_toml_file(const std::filesystem::path& file);

}  // namespace modloco::detail
