// Runs a fuzz target over files and folders without libFuzzer: the normal test suite replays every seed and
// every regression input (data/fuzz/<target>/) through the same code the fuzzer runs, with any compiler.
// Usage: <target>_replay [--min-accepted N] PATH...   (a crash or abort fails the test; so does accepting
// fewer than N inputs, which catches seed corpora that no longer get past the first check)
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

int main(int argc, char** argv) {
  std::size_t min_accepted = 0;
  std::vector<std::filesystem::path> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--min-accepted" && i + 1 < argc) {
      min_accepted = std::stoul(argv[++i]);
      continue;
    }
    const std::filesystem::path p(a);
    if (std::filesystem::is_directory(p)) {
      for (const auto& e : std::filesystem::recursive_directory_iterator(p))
        if (e.is_regular_file()) files.push_back(e.path());
    } else if (std::filesystem::is_regular_file(p)) {
      files.push_back(p);
    } else {
      std::fprintf(stderr, "replay: %s: no such file or folder\n", a.c_str());
      return 2;
    }
  }
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string bytes = ss.str();
    std::fprintf(stderr, "replay: %s (%zu bytes)\n", f.c_str(), bytes.size());
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  }
  const std::size_t ok = modloco::fuzz::accepted();
  std::printf("replay: %zu inputs, %zu accepted, none crashed\n", files.size(), ok);
  if (ok < min_accepted) {
    std::printf("replay: expected at least %zu accepted inputs: the seed corpus no longer matches the loader\n",
                min_accepted);
    return 1;
  }
  return 0;
}
