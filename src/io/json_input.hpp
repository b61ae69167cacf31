#pragma once
// JSON as modloco's loaders read it: nlohmann keeps the last of a key given twice in an object and says
// nothing, so a hand-edited file could carry two values of one field and mean either. The loaders refuse it.
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <string_view>

namespace modloco::detail {

/// a key given twice in one JSON object; field() is its path ("modules[2].mode_time")
class DuplicateJsonKey : public std::runtime_error {
 public:
  explicit DuplicateJsonKey(std::string field)
      : std::runtime_error(field + ": given twice in one object"), field_(std::move(field)) {}
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

/// parse like nlohmann::json::parse, but throw DuplicateJsonKey for a key repeated within an object
/// (nlohmann::json::parse_error for text that is not JSON, as before)
nlohmann::json parse_json_unique_keys(std::string_view text);

}  // namespace modloco::detail
