// modloco group: take a group out of an assembled world and stand it on the ground without wheels (seed ch. 4).
#include <cstdio>
#include <iostream>
#include <sstream>

#include "commands.hpp"
#include "modloco/config.hpp"
#include "modloco/files.hpp"
#include "modloco/group.hpp"
#include "modloco/world_file.hpp"

namespace modloco::cli {

namespace {
struct GroupOptions {
  std::string world, out, modules;
  int path = 0;
};

// "0-3" or "0,2,5" or "1-2,7"
std::vector<int> parse_module_list(const std::string& text, int n) {
  std::vector<int> ids;
  std::stringstream ss(text);
  std::string item;
  auto number = [&](const std::string& s) {
    std::size_t used = 0;
    int v = -1;
    try {
      v = std::stoi(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != s.size() || v < 0 || v >= n)
      throw ConfigError("--modules", 0, text, "'" + s + "' is not a module id in [0, " + std::to_string(n - 1) + "]");
    return v;
  };
  while (std::getline(ss, item, ',')) {
    const auto dash = item.find('-');
    if (dash == std::string::npos) {
      ids.push_back(number(item));
    } else {
      const int a = number(item.substr(0, dash)), b = number(item.substr(dash + 1));
      for (int i = a; i <= b; ++i) ids.push_back(i);
    }
  }
  if (ids.empty()) throw ConfigError("--modules", 0, text, "no module listed");
  return ids;
}

int run(const GroupOptions& o) {
  refuse_folder_as_output_file(o.out, "--out");
  const WorldState w = load_world_file(o.world);
  const Scenario s;  // module geometry: the defaults (world files carry no geometry of their own)
  std::vector<int> pick;
  if (!o.modules.empty()) {
    pick = parse_module_list(o.modules, static_cast<int>(w.modules.size()));
  } else {
    const auto gs = world_groups(w);
    if (gs.empty()) throw ConfigError(o.world, 0, "modules", "the world has no modules");
    pick = gs.front();
    if (o.path > 0) {
      pick = longest_path(w, gs.front());
      if (static_cast<int>(pick.size()) < o.path)
        throw ConfigError(o.world, 0, "--path", "the longest chain in the largest group has " +
                                                    std::to_string(pick.size()) + " modules, fewer than " +
                                                    std::to_string(o.path));
      pick.resize(static_cast<std::size_t>(o.path));
    }
  }
  const WorldState g = stand_group(s.module, sub_world(w, pick));
  if (world_groups(g).size() != 1)
    throw ConfigError("--modules", 0, o.modules, "the listed modules are not one connected group");
  const std::filesystem::path out(o.out);
  if (out.has_parent_path()) prepare_output_dir(out.parent_path());
  write_file_atomic(out, world_to_text(g, ""));
  std::printf("%zu modules, %zu docks%s; wrote %s (modules of %s:", g.modules.size(), g.docks.size(),
              is_tree(g) ? ", a tree" : "", o.out.c_str(), o.world.c_str());
  for (int m : pick) std::printf(" %d", m);
  std::printf(")\n");
  return kExitOk;
}
}  // namespace

void add_group_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<GroupOptions>();
  auto* cmd = app.add_subcommand("group", "take an assembled group out of a world file, without its wheels");
  cmd->add_option("--world", o->world, "world file (from modloco assemble)")->required();
  cmd->add_option("--out", o->out, "group file to write (a world file)")->required()->type_name("FILE");
  cmd->add_option("--path", o->path, "keep the first N modules of the longest chain of the largest group")
      ->check(CLI::Range(1, 100000));
  cmd->add_option("--modules", o->modules, "take these modules instead, e.g. 0-3 or 1,4,5")
      ->excludes("--path")
      ->type_name("LIST");
  cmd->callback([&action, o] { action = [o] { return run(*o); }; });
}

}  // namespace modloco::cli
