// modloco: the command line. It parses, calls the library and prints; it never simulates by itself.
#include <iostream>

#include "commands.hpp"
#include "modloco/config.hpp"
#include "modloco/files.hpp"
#include "modloco/version.hpp"
#include "modloco/world_file.hpp"

int main(int argc, char** argv) {
  CLI::App app{"modloco " + std::string(modloco::version()) +
               ": self-assembling modular robots and the self-organisation of their locomotion"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(modloco::version()));
  modloco::cli::Action action;
  modloco::cli::add_demo_command(app, action);
  modloco::cli::add_assemble_command(app, action);
  modloco::cli::add_gaits_command(app, action);
  modloco::cli::add_group_command(app, action);
  modloco::cli::add_sweep_command(app, action);
  modloco::cli::add_optimise_command(app, action);
  modloco::cli::add_learn_command(app, action);
  modloco::cli::add_config_command(app, action);
  modloco::cli::add_view_command(app, action);
  modloco::cli::finish_options(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return modloco::cli::report_parse_error(app, e, std::vector<std::string>(argv + 1, argv + argc));
  }
  try {
    return action ? action() : 0;
  } catch (const modloco::ConfigError& e) {
    std::cerr << "modloco: " << e.what() << "\n";
    return modloco::cli::kExitBadInput;
  } catch (const modloco::WorldFileError& e) {
    std::cerr << "modloco: " << e.what() << "\n";
    return modloco::cli::kExitBadInput;
  } catch (const modloco::OutputDirError& e) {
    std::cerr << "modloco: " << e.what() << "\n";
    return modloco::cli::kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << "modloco: " << e.what() << "\n";
    return modloco::cli::kExitFailed;
  }
}
