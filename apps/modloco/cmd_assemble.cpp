#include "commands.hpp"
namespace modloco::cli {
void add_assemble_command(CLI::App&, Action&) {}
}
