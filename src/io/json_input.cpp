#include "io/json_input.hpp"

#include <set>
#include <vector>

namespace modloco::detail {

namespace {
using json = nlohmann::json;

// A SAX pass that only follows keys, before the ordinary parse builds the document. (nlohmann's parser callback
// would do it in one pass, but after every object it scans the enclosing array for discarded elements: quadratic
// in an array's length, minutes for a world file of a million modules.)
class KeyCheck : public nlohmann::json_sax<json> {
 public:
  bool null() override { return element_done(); }
  bool boolean(bool) override { return element_done(); }
  bool number_integer(number_integer_t) override { return element_done(); }
  bool number_unsigned(number_unsigned_t) override { return element_done(); }
  bool number_float(number_float_t, const string_t&) override { return element_done(); }
  bool string(string_t&) override { return element_done(); }
  bool binary(binary_t&) override { return element_done(); }
  bool start_object(std::size_t) override { return open(false); }
  bool start_array(std::size_t) override { return open(true); }
  bool end_object() override { return close(); }
  bool end_array() override { return close(); }
  bool key(string_t& k) override {
    open_.back().key = k;
    if (!open_.back().keys.insert(k).second) throw DuplicateJsonKey(path_to(k));
    return true;
  }
  // the ordinary parse that follows reports the error as it always did
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) override { return false; }

 private:
  // one frame per open object or array, with the key or index being read in it
  struct Frame {
    bool array = false;
    std::size_t index = 0;
    std::string key;
    std::set<std::string> keys;
  };
  bool open(bool array) {
    open_.push_back(Frame{array, 0, {}, {}});
    return true;
  }
  bool close() {
    open_.pop_back();
    return element_done();
  }
  bool element_done() {
    if (!open_.empty() && open_.back().array) ++open_.back().index;
    return true;
  }
  std::string path_to(const std::string& key) const {
    std::string p;
    for (std::size_t i = 0; i + 1 < open_.size(); ++i)
      p += open_[i].array ? "[" + std::to_string(open_[i].index) + "]" : (p.empty() ? "" : ".") + open_[i].key;
    return p + (p.empty() ? "" : ".") + key;
  }
  std::vector<Frame> open_;
};
}  // namespace

nlohmann::json parse_json_unique_keys(std::string_view text) {
  KeyCheck check;
  json::sax_parse(text, &check);
  return json::parse(text);
}

}  // namespace modloco::detail
