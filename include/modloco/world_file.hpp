#pragma once
/// World files (the seed's World::save/load): versioned JSON, documented in docs/world-format.md.
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

#include "modloco/params.hpp"
#include "modloco/world.hpp"

namespace modloco {

inline constexpr int kWorldFormatVersion = 1;

/// a refused world file: what() is `source: field: problem`
class WorldFileError : public std::runtime_error {
 public:
  WorldFileError(const std::string& source, std::string field, const std::string& problem);
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

/// the file text for a state; `config_hash` records which scenario made it
std::string world_to_text(const WorldState& st, const std::string& config_hash);
/// parse and validate a world file's text; throws WorldFileError naming the field
WorldState world_from_text(std::string_view text, const std::string& source);
/// read and parse a file; throws WorldFileError (also for a missing or unreadable file)
WorldState load_world_file(const std::filesystem::path& path);
/// the config hash recorded in a world file's text ("" if none)
std::string world_config_hash(std::string_view text);

}  // namespace modloco
