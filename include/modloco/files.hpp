#pragma once
/// Crash-safe file writing: results appear whole or not at all.
#include <filesystem>
#include <stdexcept>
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

/// create `dir` (and parents) and check that it is writable; throws OutputDirError naming it otherwise
void prepare_output_dir(const std::filesystem::path& dir);

/// read a whole file; throws std::runtime_error naming the path (missing, a directory, unreadable)
std::string read_file(const std::filesystem::path& path);

}  // namespace modloco
