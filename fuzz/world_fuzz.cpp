// Fuzz target: world files (`assemble --load`, `group --world`, `optimise --group`). The bytes are a world file;
// a refusal must be a WorldFileError. An accepted state must write back to a file that reads back the same, and
// must be usable the way the commands use it: rebuilt as a World and stepped, its groups taken and stood.
#include "fuzz_util.hpp"
#include "modloco/group.hpp"
#include "modloco/world.hpp"
#include "modloco/world_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace modloco;
  WorldState st;
  try {
    st = world_from_text(fuzz::as_text(data, size), "fuzz.json");
  } catch (const WorldFileError&) {
    return 0;
  }
  ++fuzz::accepted();
  const std::string text = world_to_text(st, "0000000000000000");
  try {
    if (world_to_text(world_from_text(text, "rewritten"), "0000000000000000") != text)
      fuzz::property_failed("an accepted world does not write back to the same file");
  } catch (const WorldFileError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    fuzz::property_failed("an accepted world writes a file that is refused");
  }
  const Scenario s;
  {
    World w(s, st);
    for (int i = 0; i < 3; ++i) w.step();
    (void)w.state();
  }
  const auto groups = world_groups(st);
  if (!groups.empty()) {
    const WorldState g = stand_group(s.module, sub_world(st, groups.front()));
    (void)is_tree(g);
    (void)longest_path(st, groups.front());
  }
  return 0;
}
