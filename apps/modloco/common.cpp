// Shared pieces of the subcommands: scenario flags and progress display.
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>

#include "commands.hpp"
#include "modloco/config.hpp"
#include "modloco/files.hpp"
#include "modloco/names.hpp"

namespace modloco::cli {

namespace {
double now_s() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

// type names of the options that are kept as text (so that the parameter table checks their range and names the
// key); CLI11 would show them all as TEXT
const std::map<std::string, std::string>& text_option_types() {
  static const std::map<std::string, std::string> types = {
      {"--config", "FILE"},        {"--set", "KEY=VALUE"},         {"--out", "DIR"},
      {"--load", "FILE"},          {"--world", "FILE"},            {"--trajectory", "FILE"},
      {"--params", "FILE|NAME"},   {"--group", "FILE|NAME"},       {"--modules", "INT"},
      {"--trials", "INT"},         {"--seed", "UINT"},             {"--time", "FLOAT"},
      {"--dmax", "FLOAT"},         {"--lmax", "FLOAT"},            {"--delta-max", "FLOAT"},
      {"--momentum", "FLOAT"},     {"--interval", "FLOAT"},        {"--amplitude-gain", "FLOAT"},
      {"--amplitude-control", "FLOAT"}, {"--improved-control", "FLOAT"}, {"--improved-gain", "FLOAT"},
      {"--link-type", "a|b|c"},    {"--algo", "NAME"},             {"--encoding", "NAME"},
      {"--budget", "DURATION"},    {"--option", "KEY=VALUE"},      {"run_dir", "DIR"},
      {"--video", "FILE"},         {"--video-size", "WIDTHxHEIGHT"}, {"--method", "NAME"}};
  return types;
}

// digits only: no sign, exponent, hexadecimal or blanks, which strtoull-style parsing would bend into a seed
std::string seed_problem(std::string& text) {
  std::uint64_t v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size() || v > kMaxSeed)
    return "'" + text + "' is not a seed (allowed: a whole number in [0, " + std::to_string(kMaxSeed) + "])";
  return {};
}

// the nearest of `names` to `word`, or "" when none is near enough to be what was meant
std::string nearest(const std::string& word, const std::vector<std::string>& names) {
  std::string best;
  std::size_t best_d = std::max<std::size_t>(2, word.size() / 4) + 1;
  for (const auto& n : names) {
    const std::size_t d = edit_distance(word, n);
    if (d < best_d) {
      best_d = d;
      best = n;
    }
  }
  return best;
}

}  // namespace

void finish_options(CLI::App& app) {
  const CLI::Validator seed(seed_problem, "", "seed");
  for (CLI::App* cmd : app.get_subcommands([](CLI::App*) { return true; }))
    for (CLI::Option* opt : cmd->get_options()) {
      const std::string name = opt->get_name();
      if (name == "--seed") opt->check(seed);
      const auto t = text_option_types().find(name);
      if (t != text_option_types().end() && opt->get_type_name() == "TEXT") opt->type_name(t->second);
    }
}

int report_parse_error(CLI::App& app, const CLI::ParseError& e, const std::vector<std::string>& args) {
  if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
  std::string message = e.what();
  std::string help = "modloco --help";
  const auto chosen = app.get_subcommands();
  if (chosen.empty()) {
    // "asemble": CLI11 only says that a command is required
    std::vector<std::string> commands;
    for (const CLI::App* c : app.get_subcommands([](CLI::App*) { return true; })) commands.push_back(c->get_name());
    for (const auto& a : args) {
      if (a.empty() || a[0] == '-') continue;
      const std::string best = nearest(a, commands);
      std::string all;
      for (const auto& c : commands) all += (all.empty() ? "" : ", ") + c;
      message = "unknown command '" + a + "'" +
                (best.empty() ? "; the commands are " + all : " (did you mean '" + best + "'?)");
      break;
    }
  } else {
    CLI::App* cmd = chosen.back();
    help = "modloco " + cmd->get_name() + " --help";
    std::vector<std::string> options;
    for (const CLI::Option* opt : cmd->get_options())
      for (const auto& l : opt->get_lnames()) options.push_back("--" + l);
    for (const auto& extra : app.remaining(true)) {
      if (extra.size() < 3 || extra.compare(0, 2, "--") != 0) continue;
      const std::string flag = extra.substr(0, extra.find('='));
      const std::string best = nearest(flag, options);
      if (!best.empty()) message += "; unknown option " + flag + " (did you mean " + best + "?)";
    }
  }
  // one line, as every refusal of bad input (docs/hardening.md)
  std::cerr << "modloco: " << message << "; see '" << help << "'\n";
  return kExitBadInput;
}

std::filesystem::path installed_data_dir() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return {};
  // MODLOCO_DATA_FROM_BIN: the install's data folder relative to its bin folder (CMakeLists.txt)
  return (exe.parent_path() / MODLOCO_DATA_FROM_BIN).lexically_normal();
}

std::string find_input(const std::string& given, const std::string& option, const char* kind, const char* ext) {
  std::error_code ec;
  if (given.empty() || std::filesystem::exists(given, ec)) return given;
  const std::filesystem::path dir = installed_data_dir() / kind;
  std::filesystem::path name(given);
  if (name.parent_path() == std::filesystem::path("data") / kind) name = name.filename();
  if (name.has_parent_path()) return given;  // a path, not a name: the loader says what is wrong with it
  for (const auto& p : {dir / name, dir / (name.string() + ext)})
    if (std::filesystem::is_regular_file(p, ec)) return p.string();
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec))
    if (entry.path().extension() == ext) names.push_back(entry.path().stem().string());
  std::sort(names.begin(), names.end());
  std::string shipped;
  for (const auto& n : names) shipped += (shipped.empty() ? "" : ", ") + n;
  throw ConfigError(option, 0, given,
                    shipped.empty() ? "cannot read: no such file (and no presets installed in " + dir.string() + ")"
                                    : "cannot read: no such file, nor a preset of that name (in " + dir.string() +
                                          ": " + shipped + ")");
}

void refuse_folder_as_output_file(const std::filesystem::path& file, const char* option) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec))
    throw OutputDirError(std::string(option) + ": " + file.string() + " is a folder; name the file to write");
}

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
