// Fuzz target: trajectory files (`modloco view`). The bytes are a trajectory.mlt; a refusal must be a
// TrajectoryError. An accepted trajectory must encode again (or be refused for storage with invalid_argument,
// as encode_trajectory documents: quantisation can round a value just past its range).
#include "fuzz_util.hpp"
#include "modloco/trajectory.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace modloco;
  Trajectory t;
  try {
    t = decode_trajectory(fuzz::as_text(data, size));
  } catch (const TrajectoryError&) {
    return 0;
  }
  ++fuzz::accepted();
  for (const auto& seg : t.segments) {
    if (seg.poses.size() != seg.frames() * seg.bodies() * 7) fuzz::property_failed("pose count");
    for (std::size_t f = 0; f < seg.frames(); ++f)
      for (std::size_t m = 0; m < seg.modules.size(); ++m) (void)seg.poses.at(seg.at(f, m, Part::short_part));
  }
  try {
    (void)encode_trajectory(t);
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
