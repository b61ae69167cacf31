#pragma once
// Shared by the fuzz targets: the bytes as text, a scratch folder per process, and a count of the inputs the
// library accepted (the replay program checks that seed corpora still reach past the first refusal).
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

namespace modloco::fuzz {

/// inputs that the library loaded without refusing them (incremented by the targets)
inline std::size_t& accepted() {
  static std::size_t n = 0;
  return n;
}

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

/// a folder for this process's scratch files, removed at exit; under /dev/shm when it exists (no disk writes)
inline const std::filesystem::path& scratch_root() {
  static const std::filesystem::path root = [] {
    std::filesystem::path base = std::filesystem::exists("/dev/shm") ? std::filesystem::path("/dev/shm")
                                                                      : std::filesystem::temp_directory_path();
    auto p = base / ("modloco-fuzz-" + std::to_string(::getpid()));
    std::filesystem::remove_all(p);
    std::filesystem::create_directories(p);
    static const std::filesystem::path copy = p;
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(copy, ec);
    });
    return p;
  }();
  return root;
}

inline void write_bytes(const std::filesystem::path& p, std::string_view bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

/// a property of an accepted input does not hold: a bug even though nothing crashed
[[noreturn]] inline void property_failed(const char* what) {
  std::fprintf(stderr, "fuzz: property failed: %s\n", what);
  std::abort();
}

}  // namespace modloco::fuzz
