#pragma once
// The offline HTML replay: the page bundled at build time (viewer/) with a trajectory file embedded in it.
#include <string>
#include <string_view>

namespace modloco::cli {

/// false when the build had no npm and the viewer was left out
bool viewer_available();
/// the page with `trajectory_bytes` (a trajectory file, docs/viewer.md) embedded as base64; the bytes are
/// validated first (throws modloco::TrajectoryError). Throws std::runtime_error when the viewer is not built.
std::string replay_html(std::string_view trajectory_bytes);

}  // namespace modloco::cli
