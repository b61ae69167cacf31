// Fuzz target: optimisation checkpoints (`modloco optimise --resume`). The bytes are the checkpoint file of an
// output folder; the run is resumed through run_optimisation, as the command does. A refusal must be
// std::invalid_argument or std::runtime_error (what run_optimisation documents); anything else, a crash or a
// run that never ends is a bug.
//
// The problem is the command's gait problem (optim::gait_problem) for data/groups/chain4.json (kept as it was when the seeds were
// made, in data/fuzz/checkpoint/group/: same name, bounds, blocks and cost,
// so checkpoints written by `modloco optimise --group data/groups/chain4.json` resume here) with a cheap
// stand-in fitness instead of the physics. The algorithm, seed and options are read from the checkpoint's
// own identity when it has one, so one corpus covers every algorithm. gnuplot is kept off PATH: the figure
// is not what is being tested.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "fuzz_util.hpp"
#include "modloco/group.hpp"
#include "modloco/locomotion.hpp"
#include "modloco/optim/driver.hpp"
#include "modloco/optim/gait_problem.hpp"
#include "modloco/world_file.hpp"

namespace {

using nlohmann::json;
using namespace modloco;

struct GroupSetup {
  Scenario s;
  WorldState group;
  GroupSetup() {
    group = optim::load_gait_group(MODLOCO_SOURCE_DIR "/data/fuzz/checkpoint/group/chain4.json", s);
    setenv("PATH", "/nonexistent-modloco-fuzz", 1);
  }
};

// the command's problem (optim/gait_problem.hpp), scored by a smooth function of the genes instead of physics
optim::Problem gait_problem(const GroupSetup& g, Encoding e) {
  optim::Problem p = optim::gait_problem(g.s, g.group, e);
  p.fitness = [](const optim::Genes& x) {
    double f = 0;
    for (std::size_t i = 0; i < x.size(); ++i) f -= (x[i] - 0.3) * (x[i] - 0.3) * static_cast<double>(1 + i % 3);
    return optim::Evaluation{f, "", -1};
  };
  return p;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const GroupSetup setup;
  const std::string_view text = fuzz::as_text(data, size);

  // what the folder's run was, when the checkpoint says so; the loader checks it all again
  optim::Settings settings;
  settings.algo = "sa";
  settings.handle_signals = false;
  Encoding enc = Encoding::harmonic;
  double spent = 0;
  std::uint64_t rows = 0;
  std::string best = "0";
  const json peek = json::parse(text, nullptr, false);
  if (peek.is_object()) {
    if (auto id = peek.find("identity"); id != peek.end() && id->is_object()) {
      if (auto a = id->find("algo"); a != id->end() && a->is_string()) settings.algo = a->get<std::string>();
      // checkpoints name the budget stop only when it is "exact"
      settings.budget_stop = optim::BudgetStop::step;
      if (auto b = id->find("budget_stop"); b != id->end() && *b == "exact") settings.budget_stop = optim::BudgetStop::exact;
      if (auto sd = id->find("seed"); sd != id->end() && sd->is_number_unsigned()) settings.seed = sd->get<std::uint64_t>();
      if (auto o = id->find("options"); o != id->end() && o->is_object())
        for (const auto& [k, v] : o->items())
          if (v.is_string()) settings.options[k] = v.get<std::string>();
      if (auto p = id->find("problem"); p != id->end() && p->is_string()) {
        const std::string name = p->get<std::string>();
        if (name.find("/network/") != std::string::npos) enc = Encoding::network;
        if (name.find("/phase/") != std::string::npos) enc = Encoding::phase;
      }
    }
    if (auto sp = peek.find("sim_seconds"); sp != peek.end() && sp->is_number()) {
      const double v = sp->get<double>();
      if (std::isfinite(v) && v >= 0 && v < 1e9) spent = v;
    }
    if (auto r = peek.find("log_rows"); r != peek.end() && r->is_number_unsigned())
      rows = std::min<std::uint64_t>(r->get<std::uint64_t>(), 100000);
    // the loader checks the log's last best against the checkpoint's, as the driver writes both
    if (auto b = peek.find("best"); b != peek.end() && b->is_object())
      if (auto f = b->find("fitness"); f != b->end() && f->is_number()) {
        char buf[64];
        const auto res = std::to_chars(buf, buf + sizeof buf, f->get<double>());
        best = std::string(buf, res.ptr);
      }
  }
  const optim::Problem problem = gait_problem(setup, enc);
  // resume for at most a couple of evaluations more than the checkpoint has spent
  settings.budget_seconds = spent + 2 * problem.sim_seconds;

  const std::filesystem::path dir = fuzz::scratch_root() / "run";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  fuzz::write_bytes(dir / "checkpoint", text);
  std::string log = "step,evaluations,sim_seconds,best,current,temperature\n";
  for (std::uint64_t i = 0; i < rows; ++i) log += std::to_string(i) + ",0,0," + (i + 1 == rows ? best : "0") + ",0,\n";
  fuzz::write_bytes(dir / "log.csv", log);

  optim::SerialEvaluator evaluator(problem);
  try {
    (void)optim::run_optimisation(problem, evaluator, settings, dir, true);
  } catch (const std::invalid_argument&) {
    return 0;
  } catch (const std::runtime_error&) {
    return 0;
  }
  ++fuzz::accepted();
  return 0;
}
