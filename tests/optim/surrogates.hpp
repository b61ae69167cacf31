#pragma once
// Cheap stand-ins for a gait evaluation: smooth and multimodal functions on normalised genes, with a nominal
// simulated cost, so the optimisers can be tested without physics.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "modloco/optim/problem.hpp"

namespace optim_test {

namespace fs = std::filesystem;
using modloco::optim::Evaluation;
using modloco::optim::Genes;
using modloco::optim::Problem;

/// the optimum of every surrogate: spread over the box, never on a bound
inline double centre(std::size_t i, std::size_t d) {
  return 0.2 + 0.6 * static_cast<double>(i) / std::max<double>(1, d - 1);
}

/// -sum (x - c)^2, maximum 0 at c; throws if called outside [0, 1] (the engine promises it never is)
inline Problem sphere(std::size_t d, double cost = 20, std::string name = "sphere") {
  Problem p;
  p.name = std::move(name) + std::to_string(d);
  p.lower.assign(d, 0.0);
  p.upper.assign(d, 1.0);
  p.sim_seconds = cost;
  p.fitness = [d](const Genes& x) {
    double s = 0;
    for (std::size_t i = 0; i < d; ++i) {
      if (!(x[i] >= 0 && x[i] <= 1))
        throw std::logic_error("sphere: gene " + std::to_string(i) + " outside [0, 1]");
      s += (x[i] - centre(i, d)) * (x[i] - centre(i, d));
    }
    return Evaluation{-s, s < 0.01 ? "close" : "", -1};
  };
  return p;
}

/// negated shifted Rastrigin on z = 2 (x - c): maximum 0 at c, many local maxima
inline Problem rastrigin(std::size_t d, double cost = 20) {
  Problem p;
  p.name = "rastrigin" + std::to_string(d);
  p.lower.assign(d, 0.0);
  p.upper.assign(d, 1.0);
  p.sim_seconds = cost;
  p.fitness = [d](const Genes& x) {
    double s = 10.0 * static_cast<double>(d);
    for (std::size_t i = 0; i < d; ++i) {
      const double z = 2 * (x[i] - centre(i, d));
      s += z * z - 10 * std::cos(2 * M_PI * z);
    }
    return Evaluation{-s, "", -1};
  };
  return p;
}

/// burn about `us` microseconds of CPU (a stand-in for simulation work, so runs can be killed mid-way)
inline void spin(int us) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(us);
  volatile double x = 1;
  while (std::chrono::steady_clock::now() < until) x = x * 1.0000001 + 1e-9;
}

inline std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// a fresh empty folder unique to this process; in /dev/shm when there is one, because every step of a run
/// fsyncs its checkpoint and on a disk that alone would make these tests slow
inline fs::path scratch_base() {
  std::error_code ec;
  const fs::path base = fs::is_directory("/dev/shm", ec) ? fs::path("/dev/shm") : fs::temp_directory_path();
  return base / ("modloco_optim_" + std::to_string(::getpid()));
}

inline fs::path fresh_dir(const std::string& name) {
  const fs::path d = scratch_base() / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace optim_test
