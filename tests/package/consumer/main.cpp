// Links the installed library and simulates through it: three modules wander and may dock for two
// simulated seconds. Prints one line the package test checks.
#include <cstdio>

#include "modloco/assembly.hpp"
#include "modloco/version.hpp"

int main() {
  modloco::Scenario s;
  s.assembly.modules = 3;
  s.assembly.time = 2;
  auto world = modloco::make_assembly_world(s);
  const modloco::AssemblyRun run = modloco::run_assembly(*world, s.assembly.time);
  std::printf("modloco %s consumer: %d modules, %.3f s simulated, exploded %d\n", modloco::version(),
              world->module_count(), world->time(), run.exploded ? 1 : 0);
  return run.exploded ? 1 : 0;
}
