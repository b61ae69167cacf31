#pragma once
/// Crash-safe file writing: results appear whole or not at all.
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>

namespace modloco {

/// an output folder that cannot be used (not creatable, not a folder, not writable): bad input, exit code 2
class OutputDirError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// write `data` to `path` through a temporary file in the same folder, fsync it, then rename over `path`;
/// throws std::runtime_error naming the path when it cannot
void write_file_atomic(const std::filesystem::path& path, std::string_view data);
/// append `data` to `path` (made if missing) and flush it to the disk before returning: a log row written is a log
/// row kept, whenever the process is killed after
void append_file_durably(const std::filesystem::path& path, std::string_view data);

/// create `dir` (and parents) and check that it is writable; throws OutputDirError naming it otherwise
void prepare_output_dir(const std::filesystem::path& dir);

/// the largest input read_file takes unless told otherwise (bytes): world, group, best.json and checkpoint files;
/// a world of the loader's 100 000 modules is about 160 MB
inline constexpr std::uintmax_t kMaxInputBytes = 256u << 20;
/// the largest recording `modloco view` and the demo read (bytes): recordings are compressed, a 25-module demo's
/// is a few MB
inline constexpr std::uintmax_t kMaxTrajectoryBytes = 4ull << 30;
/// no limit: for a run's own growing records (a sweep's runs.jsonl), of which a limit would refuse a long run
inline constexpr std::uintmax_t kNoInputLimit = UINTMAX_MAX;
/// the largest scenario or sweep file (TOML; bytes): a full dump of every parameter is about 10 kB
inline constexpr std::uintmax_t kMaxTomlBytes = 16u << 20;

/// read a whole regular file of at most `max_bytes`; throws std::runtime_error naming the path (missing, a
/// directory, not a regular file (a pipe or a device: never opened for reading, so never waited on), larger
/// than `max_bytes`, unreadable)
std::string read_file(const std::filesystem::path& path, std::uintmax_t max_bytes = kMaxInputBytes);

}  // namespace modloco
