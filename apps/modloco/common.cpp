// Shared pieces of the subcommands: scenario flags and progress display.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>

#include "commands.hpp"
#include "modloco/config.hpp"

namespace modloco::cli {

namespace {
double now_s() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}
}  // namespace

void ScenarioFlags::add_to(CLI::App* app) {
  app->add_option("--config", config_file, "scenario file (TOML); see 'modloco config --dump'");
  app->add_option("--set", sets, "override one key, e.g. --set dock.l_max_cm=0.6 (repeatable)");
}

Scenario ScenarioFlags::build(const std::function<void(Scenario&)>& overrides) const {
  return build_from(Scenario{}, overrides);
}

Scenario ScenarioFlags::build_from(Scenario s, const std::function<void(Scenario&)>& overrides) const {
  if (!config_file.empty()) apply_toml_file(s, config_file);
  for (const auto& kv : sets) {
    const auto eq = kv.find('=');
    if (eq == std::string::npos) throw ConfigError("--set", 0, kv, "expected key=value");
    set_param(s, kv.substr(0, eq), kv.substr(eq + 1), "--set");
  }
  if (overrides) overrides(s);
  validate(s);
  return s;
}

Progress::Progress(std::string label) : label_(std::move(label)), tty_(isatty(2) != 0), start_(now_s()) {}

void Progress::update(double fraction, const std::string& detail) {
  if (!tty_) return;
  const double t = now_s();
  if (t - last_ < 0.2 && fraction < 1) return;
  last_ = t;
  const double elapsed = t - start_;
  char eta[32] = "--:--";
  if (fraction > 1e-3) {
    const int left = static_cast<int>(elapsed * (1 - fraction) / fraction + 0.5);
    std::snprintf(eta, sizeof eta, "%d:%02d", left / 60, left % 60);
  }
  std::fprintf(stderr, "\r%s %5.1f%%  %s  ETA %s   ", label_.c_str(), 100 * fraction, detail.c_str(), eta);
  std::fflush(stderr);
}

void Progress::done() {
  if (tty_ && last_ >= 0) std::fprintf(stderr, "\n");
}

bool join_mpi(const char* command, std::optional<MpiSession>& mpi) {
  if (!MpiSession::launched()) return true;
  if (MpiSession::available()) {
    mpi.emplace();
    return true;
  }
  const char* size = std::getenv("OMPI_COMM_WORLD_SIZE");
  if (!size || std::atoi(size) <= 1) return true;  // one rank: run as without mpirun
  const char* rank = std::getenv("OMPI_COMM_WORLD_RANK");
  if (!rank || std::atoi(rank) == 0)
    std::cerr << "modloco: " << command << ": started by mpirun, but this modloco was built without MPI "
                 "(install libopenmpi-dev and rebuild, or run without mpirun and use --jobs N)\n";
  return false;
}

}  // namespace modloco::cli
