#include "io/json_input.hpp"

#include <set>
#include <vector>

namespace modloco::detail {

nlohmann::json parse_json_unique_keys(std::string_view text) {
  using json = nlohmann::json;
  // where the parser is: one frame per open object or array, with the key or index being read in it
  struct Frame {
    bool array = false;
    std::size_t index = 0;
    std::string key;
    std::set<std::string> keys;
  };
  std::vector<Frame> open;
  auto path_to = [&](const std::string& key) {
    std::string p;
    for (std::size_t i = 0; i + 1 < open.size(); ++i)
      p += open[i].array ? "[" + std::to_string(open[i].index) + "]" : (p.empty() ? "" : ".") + open[i].key;
    return p + (p.empty() ? "" : ".") + key;
  };
  auto element_done = [&]() {
    if (!open.empty() && open.back().array) ++open.back().index;
  };
  const json::parser_callback_t check = [&](int, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start:
        open.push_back(Frame{event == json::parse_event_t::array_start, 0, {}, {}});
        break;
      case json::parse_event_t::key:
        open.back().key = parsed.get<std::string>();
        if (!open.back().keys.insert(open.back().key).second) throw DuplicateJsonKey(path_to(open.back().key));
        break;
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        open.pop_back();
        element_done();
        break;
      case json::parse_event_t::value:
        element_done();
        break;
    }
    return true;
  };
  return json::parse(text, check);
}

}  // namespace modloco::detail
