// Fuzz target: the lines of a sweep's runs.jsonl (read back when a sweep resumes). The bytes are the file's
// text, decoded line by line against the sweep of data/sweeps/tiny.toml. decode_sweep_record must refuse a bad
// line by returning nothing, never by throwing or crashing. A mutated line almost never keeps a valid check,
// so each line is also decoded with its check recomputed, which lets the fuzzer reach the field checks behind it.
#include <cstdio>
#include <map>

#include "fuzz_util.hpp"
#include "modloco/rng.hpp"
#include "modloco/sweep.hpp"

namespace {

std::string with_check(std::string line) {
  const std::string key = ",\"check\":\"";
  if (const auto at = line.rfind(key); at != std::string::npos) line.resize(at);
  else if (!line.empty() && line.back() == '}') line.pop_back();
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(modloco::fnv1a(line)));
  return line + key + buf + "\"}";
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace modloco;
  static const SweepDesign design = load_sweep(MODLOCO_SOURCE_DIR "/data/sweeps/tiny.toml");
  const std::string_view text = fuzz::as_text(data, size);
  std::map<std::uint64_t, SweepRecord> kept;
  std::size_t start = 0;
  while (start < text.size()) {
    const std::size_t nl = text.find('\n', start);
    const std::string line(text.substr(start, nl == std::string_view::npos ? std::string_view::npos : nl - start));
    start = nl == std::string_view::npos ? text.size() : nl + 1;
    for (const std::string& l : {line, with_check(line)}) {
      std::string why;
      auto rec = decode_sweep_record(design, l, &why);
      if (!rec) {
        if (why.empty()) fuzz::property_failed("a refused line without a reason");
        continue;
      }
      ++fuzz::accepted();
      if (rec->values.size() != sweep_metric_names(design.command).size()) fuzz::property_failed("metric count");
      kept.emplace(rec->run, std::move(*rec));
    }
  }
  std::vector<const SweepRecord*> recs;
  for (const auto& [run, rec] : kept) recs.push_back(&rec);
  (void)sweep_aggregate_csv(design, recs);
  return 0;
}
