// Fuzz target: scenario files (TOML). The bytes are a scenario file; a refusal must be a ConfigError. An
// accepted scenario must survive what modloco does with it: its dump (`modloco config --dump`, and the text a
// sweep sends its workers) reads back to the same values.
#include "fuzz_util.hpp"
#include "modloco/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace modloco;
  Scenario s;
  try {
    apply_toml(s, fuzz::as_text(data, size), "fuzz.toml");
    validate(s);
  } catch (const ConfigError&) {
    return 0;
  }
  ++fuzz::accepted();
  const std::string dump = dump_toml(s);
  Scenario back;
  try {
    apply_toml(back, dump, "dump");
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    fuzz::property_failed("the dump of an accepted scenario is refused");
  }
  if (config_hash(back) != config_hash(s)) fuzz::property_failed("the dump reads back to other values");
  return 0;
}
