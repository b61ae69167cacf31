// The output folder of a sweep: a manifest that says which sweep it holds, runs appended one fsync'd line at
// a time, and an exclusive lock so that two sweeps never write into one folder.
#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <nlohmann/json.hpp>

#include "modloco/config.hpp"
#include "modloco/sweep.hpp"
#include "modloco/version.hpp"
#include "sweep/commands.hpp"

namespace modloco {

using json = nlohmann::json;
namespace fs = std::filesystem;

namespace {

json manifest(const SweepDesign& d) {
  json axes = json::array();
  for (const auto& a : d.axes) axes.push_back({{"key", a.key}, {"values", a.values}});
  Scenario base = d.base;
  if (detail::sweep_command_spec(d.command).seed_in_scenario)
    set_param(base, sweep_seed_key(d.command), "0", "sweep");
  json m = {{"format", "modloco-sweep-1"},
          {"fingerprint", d.fingerprint},
          {"source", d.source},
          {"command", d.command},
          {"seed", d.seed},
          {"repetitions", d.repetitions},
          {"runs", d.runs()},
          {"axes", axes},
          {"base_config_hash", config_hash(base)},
          {"version", version()}};
  if (!d.command_base.empty()) m["command_params"] = d.command_base;
  return m;
}

// what differs between a folder's manifest and this sweep, in words
std::string differences(const json& old, const json& now) {
  std::string w;
  auto add = [&](const std::string& s) { w += (w.empty() ? "" : "; ") + s; };
  for (const char* k : {"command", "seed", "repetitions", "base_config_hash", "command_params"}) {
    if (!old.contains(k) && !now.contains(k)) continue;
    const json mine = now.contains(k) ? now.at(k) : json();
    if (!old.contains(k) || old.at(k) != mine)
      add(std::string(k == std::string("base_config_hash") ? "base scenario" : k) + " " +
          (old.contains(k) ? old.at(k).dump() : std::string("?")) + " there, " + mine.dump() + " here");
  }
  if (!old.contains("axes") || old["axes"] != now["axes"])
    add("swept parameters " + (old.contains("axes") ? old["axes"].dump() : std::string("?")) + " there, " +
        now["axes"].dump() + " here");
  return w.empty() ? "a different sweep" : w;
}

void write_all(int fd, const std::string& data, const fs::path& p) {
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw std::runtime_error(p.string() + ": cannot append: " + std::strerror(errno));
    done += static_cast<std::size_t>(n);
  }
}

bool is_stale_temporary(const std::string& name) {
  const auto pos = name.rfind(".tmp.");
  if (pos == std::string::npos || pos + 5 >= name.size()) return false;
  return name.find_first_not_of("0123456789", pos + 5) == std::string::npos;
}

}  // namespace

SweepStore::SweepStore(const fs::path& dir, const SweepDesign& d) : dir_(dir), design_(d) {
  prepare_output_dir(dir);
  const fs::path man = dir / "sweep.json";
  const bool have_manifest = fs::exists(man);
  if (!have_manifest) {
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string n = e.path().filename().string();
      // sweep.toml alone: a sweep killed while it made its folder
      if (n != ".lock" && n != "sweep.toml" && !is_stale_temporary(n))
        throw SweepFolderError(dir.string() + ": not empty and holds no sweep (no sweep.json; found " + n +
                               "); choose a new or empty --out folder");
    }
  }
  lock_.emplace(dir, "sweep");  // before anything in the folder is read or changed
  if (!lock_->stale_owner().empty()) notes_.push_back("took over the lock left by " + lock_->stale_owner());
  for (const auto& e : fs::directory_iterator(dir))
    if (is_stale_temporary(e.path().filename().string())) fs::remove(e.path());

  const json now = manifest(d);
  if (have_manifest) {
    json old;
    try {
      old = json::parse(read_file(man));
    } catch (const json::exception&) {
      throw SweepFolderError(man.string() + ": damaged; this folder cannot be resumed");
    }
    if (!old.is_object() || old.value("fingerprint", "") != d.fingerprint)
      throw SweepFolderError(
          dir.string() + " holds sweep " + old.value("fingerprint", std::string("?")) + " (from " +
          old.value("source", std::string("?")) + "), but " + d.source + " is sweep " + d.fingerprint + ": " +
          differences(old, now) +
          ". Use another --out folder, or resume with the sweep.toml saved in that folder.");
    if (old.value("version", "") != now["version"].get<std::string>())
      notes_.push_back("the runs there were made by modloco " + old.value("version", std::string("?")) +
                       ", this is " + now["version"].get<std::string>());
  } else {
    write_file_atomic(dir / "sweep.toml", d.text);
    write_file_atomic(man, now.dump(1) + "\n");
  }

  const fs::path runs = dir / "runs.jsonl";
  if (fs::exists(runs)) {
    const std::string text = read_file(runs, kNoInputLimit);
    std::string kept;
    std::size_t start = 0, line_no = 0, dropped = 0;
    while (start < text.size()) {
      ++line_no;
      const std::size_t nl = text.find('\n', start);
      const bool complete = nl != std::string::npos;
      const std::string line = text.substr(start, complete ? nl - start : std::string::npos);
      start = complete ? nl + 1 : text.size();
      std::string why;
      auto rec = complete ? decode_sweep_record(d, line, &why) : std::nullopt;
      if (!complete) why = "cut short (no newline)";
      if (rec && records_.count(rec->run)) {
        rec.reset();
        why = "a second line for the same run";
      }
      if (!rec) {
        ++dropped;
        notes_.push_back("runs.jsonl line " + std::to_string(line_no) + " dropped (" + why +
                         "); its run will be redone");
        continue;
      }
      kept += line + "\n";
      records_.emplace(rec->run, std::move(*rec));
    }
    if (dropped > 0) write_file_atomic(runs, kept);
  }
  append_fd_ = ::open(runs.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_CLOEXEC, 0644);
  if (append_fd_ < 0)
    throw SweepFolderError(runs.string() + ": cannot open for appending: " + std::strerror(errno));
}

SweepStore::~SweepStore() {
  if (append_fd_ >= 0) ::close(append_fd_);
}

bool SweepStore::done(std::uint64_t run) const {
  return records_.count(run) != 0;
}

void SweepStore::append(const std::string& line) {
  std::string why;
  auto rec = decode_sweep_record(design_, line, &why);
  if (!rec) throw std::logic_error("sweep: refusing to record a line that does not read back: " + why);
  if (records_.count(rec->run)) return;
  const fs::path runs = dir_ / "runs.jsonl";
  write_all(append_fd_, line + "\n", runs);
  if (::fsync(append_fd_) != 0)
    throw std::runtime_error(runs.string() + ": cannot flush: " + std::strerror(errno));
  records_.emplace(rec->run, std::move(*rec));
}

std::vector<const SweepRecord*> SweepStore::sorted() const {
  std::vector<const SweepRecord*> v;
  v.reserve(records_.size());
  for (const auto& [run, rec] : records_) v.push_back(&rec);
  return v;
}

void SweepStore::write_aggregate() const {
  write_file_atomic(dir_ / "aggregate.csv", sweep_aggregate_csv(design_, sorted()));
}

std::vector<std::string> SweepStore::write_plots(bool* gnuplot_ok) const {
  return write_sweep_plots(design_, sorted(), dir_, gnuplot_ok);
}

}  // namespace modloco
