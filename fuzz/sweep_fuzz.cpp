// Fuzz target: sweep files (`modloco sweep --config`). The bytes are a sweep file; a refusal must be a
// ConfigError. Every run of an accepted sweep must be reachable as sweep_run does it for the workers.
#include "fuzz_util.hpp"
#include "modloco/config.hpp"
#include "modloco/sweep.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace modloco;
  SweepDesign d;
  try {
    d = parse_sweep(std::string(fuzz::as_text(data, size)), (fuzz::scratch_root() / "sweep.toml").string());
  } catch (const ConfigError&) {
    return 0;
  }
  ++fuzz::accepted();
  if (d.runs() == 0) fuzz::property_failed("an accepted sweep has no run");
  // the first and the last run, as a worker would get them
  for (std::uint64_t i : {std::uint64_t{0}, static_cast<std::uint64_t>(d.runs() - 1)}) {
    const SweepRun r = sweep_run(d, i);
    Scenario back;
    try {
      apply_toml(back, dump_toml(r.scenario), "task");
      validate(back);
    } catch (const ConfigError& e) {
      std::fprintf(stderr, "%s\n", e.what());
      fuzz::property_failed("a run's scenario does not travel to a worker");
    }
    if (config_hash(back) != config_hash(r.scenario)) fuzz::property_failed("a run's scenario reads back changed");
  }
  return 0;
}
