// modloco config: print the effective scenario or the parameter table.
#include <iostream>

#include "commands.hpp"
#include "modloco/config.hpp"

namespace modloco::cli {

void add_config_command(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("config", "print the effective scenario (defaults < --config < --set)");
  auto flags = std::make_shared<ScenarioFlags>();
  auto dump = std::make_shared<bool>(false);
  auto markdown = std::make_shared<bool>(false);
  auto hash = std::make_shared<bool>(false);
  flags->add_to(cmd);
  cmd->add_flag("--dump", *dump, "print every key with its value, unit and allowed range (the default)");
  cmd->add_flag("--markdown", *markdown, "print the parameter table as Markdown (docs/parameters.md)");
  cmd->add_flag("--hash", *hash, "print only the config hash");
  // the callback keeps every flag's variable alive: CLI11 writes through references to them while it parses,
  // after this function has returned (ASan found --dump written to a freed bool)
  cmd->callback([&action, flags, dump, markdown, hash] {
    action = [flags, markdown, hash] {
      if (*markdown) {
        std::cout << parameters_markdown();
        return kExitOk;
      }
      const Scenario s = flags->build();
      if (*hash) std::cout << config_hash(s) << "\n";
      else std::cout << dump_toml(s);
      return kExitOk;
    };
  });
}

}  // namespace modloco::cli
