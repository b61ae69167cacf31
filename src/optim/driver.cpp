// The optimisation loop: one step (generation, draw, annealing level) at a time until the simulated-time
// budget is spent; after each step a log row, best.json and an atomic checkpoint, in that order, so a kill
// at any moment loses at most the step in flight and a resume redoes it identically.
#include "modloco/optim/driver.hpp"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <boost/archive/text_iarchive.hpp>
#include <boost/archive/text_oarchive.hpp>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <csignal>
#include <cstring>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <pagmo/algorithm.hpp>
#include <pagmo/population.hpp>
#include <pagmo/problem.hpp>
#include <sstream>
#include <new>
#include <optional>
#include <stdexcept>

#include "modloco/csv.hpp"
#include "modloco/files.hpp"
#include "modloco/plot.hpp"
#include "modloco/rng.hpp"
#include "modloco/run_lock.hpp"
#include "modloco/version.hpp"
#include "io/json_input.hpp"
#include "optim/bridge.hpp"
#include "optim/registry.hpp"
#include "optim/uda.hpp"

namespace modloco::optim {

namespace {

using nlohmann::json;
// version 2 added `pagmo_check`: the archive is read only when its hash matches (docs/hardening.md, finding 5)
constexpr int kCheckpointVersion = 2;
constexpr const char* kLogHeader = "step,evaluations,sim_seconds,best,current,temperature\n";
constexpr std::uint64_t kStallSteps = 1000;

std::string fmt(double v) {
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, end);
}

std::string hex(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::uint64_t hash_doubles(const std::vector<double>& v, std::uint64_t h) {
  return fnv1a(std::string_view(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double)), h);
}

// what a resumed run must share with the one that wrote the checkpoint
std::string problem_signature(const Problem& p) {
  std::uint64_t h = fnv1a(p.name);
  h = hash_doubles(p.lower, h);
  h = hash_doubles(p.upper, h);
  h = hash_doubles({p.sim_seconds}, h);
  for (const auto& b : p.blocks) {
    std::string s = "|";
    for (std::size_t g : b) s += std::to_string(g) + ",";
    h = fnv1a(s, h);
  }
  return hex(h);
}

// SIGINT/SIGTERM during a run: note it, and let a second one act as usual
volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_stop_signal(int sig) {
  g_stop = 1;
  struct sigaction dfl {};
  dfl.sa_handler = SIG_DFL;
  ::sigemptyset(&dfl.sa_mask);
  ::sigaction(sig, &dfl, nullptr);
}

class SignalGuard {
 public:
  explicit SignalGuard(bool on) : on_(on) {
    g_stop = 0;
    if (!on_) return;
    struct sigaction sa {};
    sa.sa_handler = on_stop_signal;
    ::sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    ::sigaction(SIGINT, &sa, &old_int_);
    ::sigaction(SIGTERM, &sa, &old_term_);
  }
  ~SignalGuard() {
    if (!on_) return;
    ::sigaction(SIGINT, &old_int_, nullptr);
    ::sigaction(SIGTERM, &old_term_, nullptr);
  }
  SignalGuard(const SignalGuard&) = delete;
  SignalGuard& operator=(const SignalGuard&) = delete;

 private:
  bool on_;
  struct sigaction old_int_ {};
  struct sigaction old_term_ {};
};

struct LogRow {
  std::uint64_t step, evaluations;
  double sim_seconds, best, current;
  std::optional<double> temperature;
  std::string text() const {
    return csv_row({std::to_string(step), std::to_string(evaluations), fmt(sim_seconds), fmt(best), fmt(current),
                    temperature ? fmt(*temperature) : std::string()});
  }
};

json genes_json(const Genes& g) {
  json a = json::array();
  for (double v : g) a.push_back(v);
  return a;
}

// a checkpoint's numbers as the driver writes them: counts non-negative integers, seconds finite and >= 0,
// fitnesses finite. Anything else is damage: cast as it stands it would be undefined (1e300 to an integer)
// or resume into a budget that is never reached (a negative sim_seconds).
[[noreturn]] void damaged(const std::string& source, const std::string& what) {
  throw OutputDirError(source + ": damaged checkpoint: " + what);
}
std::uint64_t count_at(const json& j, const char* key, const std::string& source) {
  const json& v = j.at(key);
  if (!v.is_number_unsigned()) damaged(source, std::string(key) + " is not a non-negative integer");
  return v.get<std::uint64_t>();
}
double finite_at(const json& j, const char* key, const std::string& source) {
  const json& v = j.at(key);
  if (!v.is_number() || !std::isfinite(v.get<double>())) damaged(source, std::string(key) + " is not a finite number");
  return v.get<double>();
}
double seconds_at(const json& j, const char* key, const std::string& source) {
  const double v = finite_at(j, key, source);
  if (v < 0) damaged(source, std::string(key) + " is negative");
  return v;
}
// an object holding exactly these keys: a checkpoint is written whole by this program, so anything else is damage
void only_keys(const json& j, const std::string& where, std::initializer_list<const char*> keys,
               const std::string& source) {
  if (!j.is_object()) damaged(source, (where.empty() ? "the file" : where) + " is not an object");
  for (const char* k : keys)
    if (!j.contains(k)) damaged(source, where + (where.empty() ? "" : ".") + k + " is missing");
  for (auto it = j.begin(); it != j.end(); ++it)
    if (std::none_of(keys.begin(), keys.end(), [&](const char* k) { return it.key() == k; }))
      damaged(source, where + (where.empty() ? "" : ".") + it.key() + " is not a checkpoint field");
}
// the best point: as many genes as the problem has, each inside its bounds (evaluate refuses any other)
Genes genes_at(const json& j, const Problem& p, const std::string& source, const std::string& where = "best") {
  const json& a = j.at("genes");
  if (!a.is_array() || a.size() != p.dimension())
    damaged(source, where + ".genes is not an array of " + std::to_string(p.dimension()) + " numbers");
  Genes g;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!a[i].is_number()) damaged(source, where + ".genes[" + std::to_string(i) + "] is not a number");
    const double v = a[i].get<double>();
    if (!(v >= p.lower[i] && v <= p.upper[i]))
      damaged(source, where + ".genes[" + std::to_string(i) + "] = " + fmt(v) + " is outside [" + fmt(p.lower[i]) +
                          ", " + fmt(p.upper[i]) + "]");
    g.push_back(v);
  }
  return g;
}

const char* status_name(RunStatus s, bool running) {
  if (running) return "running";
  switch (s) {
    case RunStatus::complete:
      return "complete";
    case RunStatus::interrupted:
      return "interrupted";
    case RunStatus::stalled:
      return "stalled";
  }
  return "?";
}

std::string plot_script(const std::string& title, const std::string& fitness_label, double total_seconds) {
  double div = 1;
  std::string unit = "s";
  if (total_seconds >= 2 * 86400) {
    div = 86400;
    unit = "d";
  } else if (total_seconds >= 2 * 3600) {
    div = 3600;
    unit = "h";
  } else if (total_seconds >= 120) {
    div = 60;
    unit = "min";
  }
  std::ostringstream s;
  s << "set datafile separator ','\n"
    << "set title '" << title << "'\n"
    << "set xlabel 'cumulative simulated time (" << unit << ")'\n"
    << "set ylabel '" << (fitness_label.empty() ? "fitness" : fitness_label) << "'\n"
    // padded ranges: the best so far ends on the largest value at the last time, which lay on the border
    << "set grid\nset autoscale xfixmax\nset offsets 0, graph 0.02, graph 0.05, graph 0.05\n"
    << "set key bottom right box opaque\n"
    // the points over the line, orange and larger: light blue at size 0.4, the key's sample was invisible
    << "plot 'log.csv' skip 1 using ($3/" << fmt(div)
    << "):4 with steps lw 2 lc rgb '#08519c' title 'best so far', \\\n"
    << "     'log.csv' skip 1 using ($3/" << fmt(div)
    << "):5 with points pt 7 ps 0.9 lc rgb '#f16913' title 'current'\n";
  return s.str();
}

class Run {
 public:
  Run(const Problem& problem, BatchEvaluator& evaluator, const Settings& settings, std::filesystem::path dir)
      : problem_(problem), settings_(settings), dir_(std::move(dir)) {
    validate(problem_);
    if (!(settings_.budget_seconds > 0) || !std::isfinite(settings_.budget_seconds))
      throw std::invalid_argument("optim: the budget must be a finite number of simulated seconds > 0, got " +
                                  fmt(settings_.budget_seconds));
    if (!settings_.initial.empty()) {
      if (settings_.initial.size() != problem_.dimension())
        throw std::invalid_argument("optim: the initial point has " +
                                    std::to_string(settings_.initial.size()) + " genes, the problem has " +
                                    std::to_string(problem_.dimension()));
      for (std::size_t i = 0; i < settings_.initial.size(); ++i)
        if (!(settings_.initial[i] >= problem_.lower[i] && settings_.initial[i] <= problem_.upper[i]))
          throw std::invalid_argument("optim: gene " + std::to_string(i) + " of the initial point (" +
                                      fmt(settings_.initial[i]) + ") is outside [" + fmt(problem_.lower[i]) +
                                      ", " + fmt(problem_.upper[i]) + "]");
    }
    try {
      meta_ = json::parse(settings_.meta_json);
    } catch (const json::exception& e) {
      throw std::invalid_argument(std::string("optim: meta_json is not JSON: ") + e.what());
    }
    if (!meta_.is_object()) throw std::invalid_argument("optim: meta_json must be a JSON object");
    options_ = detail::effective_options(settings_.algo, settings_.options);
    built_ = detail::build_algorithm(settings_.algo, settings_.options, settings_.seed, problem_);
    ledger_ = std::make_shared<detail::Ledger>(problem_, evaluator);
    if (settings_.budget_stop == BudgetStop::exact) ledger_->set_budget(settings_.budget_seconds);
  }

  RunResult go(bool resume, const std::function<void(const Progress&)>& progress) {
    prepare_output_dir(dir_);
    // one run at a time in a folder (docs/hardening.md, "Run folders"); under MPI only rank 0 gets here
    std::optional<RunLock> lock;
    if (settings_.lock_folder) lock.emplace(dir_, "optimise");
    SignalGuard guard(settings_.handle_signals);
    RunResult r;
    if (lock && !lock->stale_owner().empty()) r.lock_note = "took over the lock left by " + lock->stale_owner();
    const std::filesystem::path ck = dir_ / "checkpoint";
    if (resume) {
      if (!std::filesystem::exists(ck))
        throw OutputDirError(ck.string() + ": no checkpoint to resume from");
      load(read_file(ck), ck.string());
      rebuild_log();
      remove_stale_temporaries();
      r.resumed = true;
    } else {
      if (std::filesystem::exists(ck))
        throw OutputDirError(dir_.string() +
                                 " already holds a checkpoint: resume it, or choose another folder");
      std::error_code ec;
      std::filesystem::remove(dir_ / "log.csv", ec);
      write_file_atomic(dir_ / "log.csv", kLogHeader);
      const double least = static_cast<double>(built_.population) * problem_.sim_seconds;
      if (settings_.note && settings_.budget_seconds < least && ledger_->exact())
        settings_.note("the budget (" + format_duration(settings_.budget_seconds) + ") is less than one population (" +
                       std::to_string(built_.population) + " evaluations, about " + format_duration(least) +
                       " simulated at " + format_duration(problem_.sim_seconds) + " each): the run ends inside its "
                       "initial population, with the best of the candidates it reached; a budget of " + fmt(least) +
                       " s or more leaves time for the algorithm's own steps");
      else if (settings_.note && settings_.budget_seconds < least)
        settings_.note("the budget (" + format_duration(settings_.budget_seconds) + ") is less than one population: " +
                       "its " + std::to_string(built_.population) + " evaluations come first whatever the budget, " +
                       "about " + format_duration(least) + " simulated at " + format_duration(problem_.sim_seconds) +
                       " each (re-runs at finer steps cost more, candidates rejected early less); a budget of " +
                       fmt(least) + " s or more is spent mostly on the algorithm's own steps");
      started_ = false;
    }
    RunStatus status = RunStatus::complete;
    try {
      if (!started_) {
        at_start_ = ledger_->totals();
        initialise();
        started_ = true;
        record_step(progress);
      }
      while (ledger_->sim_seconds() < settings_.budget_seconds) {
        if (empty_steps_ >= kStallSteps) {
          status = RunStatus::stalled;
          break;
        }
        if (g_stop) {
          status = RunStatus::interrupted;
          break;
        }
        at_start_ = ledger_->totals();
        step();
        record_step(progress);
      }
    } catch (const detail::BudgetSpent&) {  // only under BudgetStop::exact
      record_cut(progress);
      r.cut = true;
    }
    write_best(status, false);
    r.plotted = plot();
    r.status = status;
    r.steps = step_;
    r.evaluations = ledger_->evaluations();
    r.sim_seconds = ledger_->sim_seconds();
    const detail::Best& b = ledger_->best();
    r.best_genes = b.genes;
    r.best = b.eval;
    r.best_at_evaluation = b.at_evaluation;
    r.best_at_seconds = b.at_seconds;
    r.unused_prefetch = ledger_->unused_prefetch();
    return r;
  }

 private:
  unsigned seed32(std::string_view purpose) const {
    return static_cast<unsigned>(derive_seed(settings_.seed, 0, purpose) & 0xffffffffu);
  }

  void initialise() {
    Rng rng(derive_seed(settings_.seed, 0, "initial population"));
    std::vector<Genes> xs(built_.population, Genes(problem_.dimension()));
    for (auto& x : xs)
      for (std::size_t g = 0; g < x.size(); ++g) x[g] = rng.uniform(problem_.lower[g], problem_.upper[g]);
    if (!settings_.initial.empty()) xs[0] = settings_.initial;
    ledger_->begin_step(detail::Ledger::Mode::direct);
    const std::vector<double> f = ledger_->evaluate(xs);
    ledger_->end_step();
    detail::PagmoProblem udp(problem_.lower, problem_.upper, problem_.name);
    udp.attach(ledger_);
    pop_ = pagmo::population(pagmo::problem{std::move(udp)}, 0u, seed32("pagmo population"));
    for (std::size_t i = 0; i < xs.size(); ++i) pop_.push_back(xs[i], {-f[i]});
    step_ = 0;
    ledger_->clear_journal();
  }

  void step() {
    const std::uint64_t before = ledger_->evaluations();
    if (built_.prefetch) {
      ledger_->begin_step(detail::Ledger::Mode::record);
      {
        const pagmo::algorithm rehearsal = built_.algo;
        rehearsal.evolve(pop_);
      }
      ledger_->set_mode(detail::Ledger::Mode::replay);
      ledger_->evaluate_recorded();
    } else {
      ledger_->begin_step(detail::Ledger::Mode::direct);
    }
    // evolved on a copy: a step the budget cuts short (BudgetSpent) leaves the algorithm as the step found it,
    // which is what the checkpoint holds and what a resume replays
    pagmo::algorithm algo = built_.algo;
    pop_ = algo.evolve(pop_);
    built_.algo = std::move(algo);
    ledger_->end_step();
    ledger_->clear_journal();
    ++step_;
    empty_steps_ = ledger_->evaluations() == before ? empty_steps_ + 1 : 0;
  }

  // The budget ran out inside a step (or the initial population). The step is abandoned: the algorithm and the
  // population stay as the step found them, and the checkpoint holds the totals from before the step and the
  // step's journal, so a resume replays the step from its answers (and a larger budget then continues it, to
  // the result one run with that budget would have had). best.json and a last log row tell what was counted; the
  // row is not among the checkpoint's log_rows, so a resume drops it.
  void record_cut(const std::function<void(const Progress&)>& progress) {
    const detail::Best& b = ledger_->best();
    const double current = started_ ? -pop_.get_f()[pop_.best_idx()][0] : b.eval.fitness;
    LogRow row{started_ ? step_ + 1 : 0, ledger_->evaluations(), ledger_->sim_seconds(), b.eval.fitness, current,
               std::nullopt};
    append_file_durably(dir_ / "log.csv", row.text());
    write_best(RunStatus::complete, true);
    write_file_atomic(dir_ / "checkpoint", started_ ? checkpoint_text(at_start_, true) : unstarted_checkpoint_text());
    if (progress) {
      Progress p;
      p.fraction = 1;
      p.step = row.step;
      p.evaluations = row.evaluations;
      p.sim_seconds = row.sim_seconds;
      p.best_fitness = row.best;
      p.current_fitness = current;
      progress(p);
    }
  }

  json journal_json() const {
    json a = json::array();
    for (const detail::Done& d : ledger_->counted_in_step())
      a.push_back({{"genes", genes_json(d.x)},
                   {"fitness", d.eval.fitness},
                   {"info", d.eval.info},
                   {"sim_seconds", d.eval.sim_seconds}});
    return a;
  }

  // a run whose budget ran out inside its initial population: nothing but the candidates evaluated so far
  std::string unstarted_checkpoint_text() const {
    json j = {{"format", "modloco optimisation checkpoint"},
              {"version", kCheckpointVersion},
              {"identity", identity()},
              {"budget_seconds", settings_.budget_seconds},
              {"started", false},
              {"partial", journal_json()}};
    return j.dump(1) + "\n";
  }

  std::optional<double> temperature() const {
    if (step_ == 0) return std::nullopt;
    if (const auto* sa = built_.algo.extract<detail::BoltzmannAnnealing>()) return sa->last_temperature();
    return std::nullopt;
  }

  void record_step(const std::function<void(const Progress&)>& progress) {
    const detail::Best& b = ledger_->best();
    const double current = -pop_.get_f()[pop_.best_idx()][0];
    LogRow row{step_, ledger_->evaluations(), ledger_->sim_seconds(), b.eval.fitness, current, temperature()};
    append_file_durably(dir_ / "log.csv", row.text());
    ++log_rows_;
    write_best(RunStatus::complete, true);
    write_file_atomic(dir_ / "checkpoint", checkpoint_text(ledger_->totals(), false));
    if (progress) {
      Progress p;
      p.fraction = std::min(1.0, ledger_->sim_seconds() / settings_.budget_seconds);
      p.step = step_;
      p.evaluations = ledger_->evaluations();
      p.sim_seconds = ledger_->sim_seconds();
      p.best_fitness = b.eval.fitness;
      p.current_fitness = current;
      p.temperature = row.temperature;
      progress(p);
    }
  }

  json base_identity() const {
    json o = json::object();
    for (const auto& [k, v] : options_) o[k] = v;
    return {{"algo", settings_.algo},
            {"seed", settings_.seed},
            {"options", o},
            {"problem", problem_.name},
            {"dimension", problem_.dimension()},
            {"problem_signature", problem_signature(problem_)},
            {"initial", settings_.initial.empty() ? std::string() : hex(hash_doubles(settings_.initial, 0))}};
  }
  // the budget rule joins the identity only when it is "exact", so that the files of "step" runs are as before
  json identity() const {
    json j = base_identity();
    if (settings_.budget_stop == BudgetStop::exact) j["budget_stop"] = budget_stop_name(settings_.budget_stop);
    return j;
  }

  // `t`: the totals to write (those of the last finished step); `cut`: with the journal of the step in flight
  std::string checkpoint_text(const detail::Totals& t, bool cut) const {
    std::ostringstream ss;
    {
      boost::archive::text_oarchive oa(ss);
      oa << built_.algo;
      oa << pop_;
    }
    const detail::Best& b = t.best;
    json j = {{"format", "modloco optimisation checkpoint"},
              {"version", kCheckpointVersion},
              {"identity", identity()},
              {"budget_seconds", settings_.budget_seconds},
              {"step", step_},
              {"empty_steps", empty_steps_},
              {"evaluations", t.evaluations},
              {"sim_seconds", t.sim_seconds},
              {"unused_prefetch", t.unused_prefetch},
              {"log_rows", log_rows_},
              {"best",
               {{"genes", genes_json(b.genes)},
                {"fitness", b.eval.fitness},
                {"info", b.eval.info},
                {"sim_seconds", b.eval.sim_seconds},
                {"at_evaluation", b.at_evaluation},
                {"at_seconds", b.at_seconds}}},
              {"pagmo", ss.str()},
              {"pagmo_check", hex(fnv1a(ss.str()))}};
    if (cut) j["partial"] = journal_json();
    return j.dump(1) + "\n";
  }

  void load(const std::string& text, const std::string& source) {
    json j;
    try {
      j = modloco::detail::parse_json_unique_keys(text);
      if (!j.is_object() || !j.contains("format") || j.at("format") != "modloco optimisation checkpoint")
        throw OutputDirError(source + ": not a modloco optimisation checkpoint");
      if (j.at("version") != kCheckpointVersion)
        throw OutputDirError(source + ": checkpoint version " + j.at("version").dump() +
                                 ", this build reads " + std::to_string(kCheckpointVersion));
      check_identity(j.at("identity"), source);
      if (j.contains("started")) {  // the budget ran out inside the initial population
        only_keys(j, "", {"format", "version", "identity", "budget_seconds", "started", "partial"}, source);
        if (j.at("started") != false) damaged(source, "started is not false");
        if (!(seconds_at(j, "budget_seconds", source) > 0)) damaged(source, "budget_seconds is not positive");
        ledger_->preload_journal(journal_at(j.at("partial"), source));
        started_ = false;
        step_ = empty_steps_ = log_rows_ = 0;
        return;
      }
      // Boost sizes a vector by the count it reads before it finds the elements missing, so a damaged count
      // costs memory and time up to the count; the archive is read only if it is the text this program wrote
      const std::string archive = j.at("pagmo").get<std::string>();
      if (j.at("pagmo_check").get<std::string>() != hex(fnv1a(archive)))
        damaged(source, "the pagmo archive does not match its check (the file was changed after it was written)");
      if (const auto p = j.find("partial"); p != j.end()) {  // the step a budget cut: optional, read and set aside
        ledger_->preload_journal(journal_at(*p, source));
        j.erase(p);
      }
      only_keys(j, "", {"format", "version", "identity", "budget_seconds", "step", "empty_steps", "evaluations",
                        "sim_seconds", "unused_prefetch", "log_rows", "best", "pagmo", "pagmo_check"}, source);
      if (!(seconds_at(j, "budget_seconds", source) > 0)) damaged(source, "budget_seconds is not positive");
      step_ = count_at(j, "step", source);
      empty_steps_ = count_at(j, "empty_steps", source);
      log_rows_ = count_at(j, "log_rows", source);
      // one log row per step and one for the initial population, which is step 0
      if (log_rows_ != step_ + 1)
        damaged(source, "log_rows " + std::to_string(log_rows_) + " for step " + std::to_string(step_) +
                            " (a checkpoint is written with one row per step and one for the start)");
      if (empty_steps_ > step_) damaged(source, "empty_steps is more than step");
      const std::uint64_t evaluations = count_at(j, "evaluations", source);
      const double sim_seconds = seconds_at(j, "sim_seconds", source);
      detail::Best b;
      const json& jb = j.at("best");
      only_keys(jb, "best", {"genes", "fitness", "info", "sim_seconds", "at_evaluation", "at_seconds"}, source);
      if (!jb.at("info").is_string()) damaged(source, "best.info is not a string");
      b.valid = true;
      b.genes = genes_at(jb, problem_, source);
      b.eval = {finite_at(jb, "fitness", source), jb.at("info").get<std::string>(),
                seconds_at(jb, "sim_seconds", source)};
      b.at_evaluation = count_at(jb, "at_evaluation", source);
      b.at_seconds = seconds_at(jb, "at_seconds", source);
      if (b.at_evaluation < 1 || b.at_evaluation > evaluations)
        damaged(source, "best.at_evaluation is not one of the " + std::to_string(evaluations) + " evaluations");
      if (b.at_seconds > sim_seconds) damaged(source, "best.at_seconds is later than sim_seconds");
      ledger_->restore(evaluations, sim_seconds, std::move(b), count_at(j, "unused_prefetch", source));
      std::istringstream ss(archive);
      boost::archive::text_iarchive ia(ss);
      pagmo::algorithm algo;
      ia >> algo;
      ia >> pop_;
      built_.algo = std::move(algo);
    } catch (const std::length_error& e) {  // a damaged count in the archive: Boost sizes a vector by it
      damaged(source, std::string("archive holds an impossible size (") + e.what() + ")");
    } catch (const std::bad_alloc&) {
      damaged(source, "archive holds an impossible size (out of memory)");
    } catch (const json::exception& e) {
      throw OutputDirError(source + ": damaged checkpoint: " + e.what());
    } catch (const modloco::detail::DuplicateJsonKey& e) {
      damaged(source, e.what());
    } catch (const boost::archive::archive_exception& e) {
      throw OutputDirError(source + ": damaged checkpoint state: " + e.what());
    }
    auto* udp = pop_.get_problem().extract<detail::PagmoProblem>();
    if (!udp) throw OutputDirError(source + ": the checkpoint's population is not a modloco problem");
    udp->attach(ledger_);
    check_population(source);
  }

  void check_identity(const json& theirs, const std::string& source) const {
    const json mine = identity();
    if (!theirs.is_object()) damaged(source, "identity is not an object");
    for (auto it = mine.begin(); it != mine.end(); ++it)
      if (!theirs.contains(it.key()) || theirs.at(it.key()) != it.value())
        throw std::invalid_argument(source + ": cannot resume: the checkpoint's " + it.key() + " is " +
                                    (theirs.contains(it.key()) ? theirs.at(it.key()).dump() : "missing") +
                                    ", this run's is " + it.value().dump());
    // and nothing the checkpoint's run had that this one lacks (budget_stop "exact" is named only when it is set)
    for (auto it = theirs.begin(); it != theirs.end(); ++it)
      if (!mine.contains(it.key()))
        throw std::invalid_argument(source + ": cannot resume: the checkpoint's " + it.key() + " is " +
                                    it.value().dump() + ", this run has none (resume with the options it began with)");
  }

  // the candidates a cut step evaluated, each as the ledger journalled it
  std::vector<detail::Done> journal_at(const json& a, const std::string& source) const {
    if (!a.is_array()) damaged(source, "partial is not an array");
    if (settings_.budget_stop != BudgetStop::exact) damaged(source, "partial in a run whose budget stop is step");
    std::vector<detail::Done> out;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string where = "partial[" + std::to_string(i) + "]";
      only_keys(a[i], where, {"genes", "fitness", "info", "sim_seconds"}, source);
      if (!a[i].at("info").is_string()) damaged(source, where + ".info is not a string");
      out.push_back({genes_at(a[i], problem_, source, where),
                     {finite_at(a[i], "fitness", source), a[i].at("info").get<std::string>(),
                      seconds_at(a[i], "sim_seconds", source)}});
    }
    return out;
  }

  // the archive's population must be of this run's problem and algorithm: pagmo and the algorithms trust it
  // (sizes index vectors), so a damaged one is refused here rather than read out of bounds later
  void check_population(const std::string& source) const {
    const auto bounds = pop_.get_problem().get_bounds();
    if (pop_.get_problem().get_nf() != 1 || bounds.first != problem_.lower || bounds.second != problem_.upper)
      damaged(source, "the population's problem has other bounds or objectives than this run's");
    if (pop_.size() != built_.population)
      damaged(source, "the population has " + std::to_string(pop_.size()) + " individuals, the algorithm " +
                          std::to_string(built_.population));
    for (std::size_t i = 0; i < pop_.size(); ++i) {
      const auto& x = pop_.get_x()[i];
      const auto& f = pop_.get_f()[i];
      bool inside = x.size() == problem_.dimension();
      for (std::size_t g = 0; inside && g < x.size(); ++g)
        inside = x[g] >= problem_.lower[g] && x[g] <= problem_.upper[g];
      if (!inside || f.size() != 1 || !std::isfinite(f[0]))
        damaged(source, "individual " + std::to_string(i) + " of the population is outside the problem");
      // every individual was evaluated, so none is fitter than the best of all evaluations
      if (-f[0] > ledger_->best().eval.fitness)
        damaged(source, "individual " + std::to_string(i) + " of the population is fitter than best.fitness");
    }
  }

  // a process killed while writing leaves its temporary file behind (write_file_atomic names them
  // <file>.tmp.<pid>)
  void remove_stale_temporaries() const {
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(dir_, ec)) {
      const std::string n = e.path().filename().string();
      for (const char* f : {"checkpoint.tmp.", "best.json.tmp.", "log.csv.tmp."})
        if (n.rfind(f, 0) == 0 && n != std::string(f) + std::to_string(::getpid()))
          std::filesystem::remove(e.path(), ec);
    }
  }

  // keep the header and the rows the checkpoint knows about; later rows belong to a step that will be redone
  void rebuild_log() {
    const std::filesystem::path p = dir_ / "log.csv";
    std::string text;
    try {
      text = read_file(p);
    } catch (const std::exception&) {
      throw OutputDirError(p.string() +
                               ": missing: cannot resume without the log the checkpoint continues");
    }
    std::size_t pos = 0;
    for (std::uint64_t line = 0; line < log_rows_ + 1; ++line) {
      const std::size_t nl = text.find('\n', pos);
      if (nl == std::string::npos)
        throw OutputDirError(p.string() + ": has " + std::to_string(line == 0 ? 0 : line - 1) +
                                 " rows, the checkpoint expects " + std::to_string(log_rows_));
      pos = nl + 1;
    }
    if (text.compare(0, std::strlen(kLogHeader), kLogHeader) != 0)
      throw OutputDirError(p.string() + ": not a modloco optimisation log");
    // the checkpoint is written after its step's row, so that row's best (written as fmt writes it) is the
    // checkpoint's best: a best.fitness edited alone (1e308) is refused rather than reported as found
    if (log_rows_ == 0) {  // a run cut inside its initial population: the header alone
      if (pos != text.size()) write_file_atomic(p, text.substr(0, pos));
      return;
    }
    const std::size_t last = text.rfind('\n', pos - 2) + 1;
    std::string best_field;
    std::size_t field_start = last;
    for (int field = 0; field < 4 && field_start < pos; ++field) {
      const std::size_t comma = text.find(',', field_start);
      if (comma == std::string::npos || comma >= pos) break;
      if (field == 3) best_field = text.substr(field_start, comma - field_start);
      field_start = comma + 1;
    }
    const std::string mine = fmt(ledger_->best().eval.fitness);
    if (best_field != mine)
      throw OutputDirError(dir_.string() + "/checkpoint: damaged checkpoint: best.fitness " + mine +
                           " is not the best of the log's last row (" +
                           (best_field.empty() ? std::string("none") : best_field) + ")");
    if (pos != text.size()) write_file_atomic(p, text.substr(0, pos));
  }

  void write_best(RunStatus status, bool running) const {
    const detail::Best& b = ledger_->best();
    json o = json::object();
    for (const auto& [k, v] : options_) o[k] = v;
    json j = {{"algo", settings_.algo},
              {"seed", settings_.seed},
              {"options", o},
              {"problem", problem_.name},
              {"fitness", b.eval.fitness},
              {"info", b.eval.info},
              {"genes", genes_json(b.genes)},
              {"evaluation_sim_seconds", b.eval.sim_seconds},
              {"found_at", {{"evaluation", b.at_evaluation}, {"sim_seconds", b.at_seconds}}},
              {"evaluations", ledger_->evaluations()},
              {"sim_seconds", ledger_->sim_seconds()},
              {"steps", step_},
              {"budget_seconds", settings_.budget_seconds},
              {"status", status_name(status, running)},
              {"modloco_version", version()},
              {"meta", meta_}};
    write_file_atomic(dir_ / "best.json", j.dump(2) + "\n");
  }

  bool plot() const {
    const std::string title =
        settings_.algo + ", seed " + std::to_string(settings_.seed) + ": " + problem_.name;
    const auto safe = [](const std::string& text) {  // both go inside '...' in the script
      std::string out;
      for (char c : text) out += (c == '\'' ? '"' : c);
      return out;
    };
    return plot_with_gnuplot(dir_, "progress",
                             plot_script(safe(title), safe(problem_.fitness_label), ledger_->sim_seconds()));
  }

  const Problem& problem_;
  const Settings& settings_;
  std::filesystem::path dir_;
  json meta_;
  detail::Options options_;
  detail::BuiltAlgorithm built_;
  std::shared_ptr<detail::Ledger> ledger_;
  pagmo::population pop_;
  std::uint64_t step_ = 0;
  std::uint64_t empty_steps_ = 0;
  std::uint64_t log_rows_ = 0;
  bool started_ = true;     // the initial population has been evaluated (false: cut inside it, or not yet)
  detail::Totals at_start_; // the ledger's totals when the step in flight began
};

}  // namespace

RunResult run_optimisation(const Problem& problem, BatchEvaluator& evaluator, const Settings& settings,
                           const std::filesystem::path& out_dir, bool resume,
                           const std::function<void(const Progress&)>& progress) {
  Run run(problem, evaluator, settings, out_dir);
  return run.go(resume, progress);
}

const char* budget_stop_name(BudgetStop b) { return b == BudgetStop::exact ? "exact" : "step"; }

BudgetStop parse_budget_stop(std::string_view name) {
  if (name == "step") return BudgetStop::step;
  if (name == "exact") return BudgetStop::exact;
  throw std::invalid_argument("optim: budget stop '" + std::string(name) + "' is not \"step\" or \"exact\"");
}

double minimum_budget(const Problem& problem, const Settings& settings) {
  validate(problem);
  const detail::BuiltAlgorithm b = detail::build_algorithm(settings.algo, settings.options, settings.seed, problem);
  return static_cast<double>(b.population) * problem.sim_seconds;
}

double parse_budget(std::string_view text) {
  const std::string orig(text);
  auto bad = [&](const std::string& why) {
    return std::invalid_argument(
        "optim: budget '" + orig + "' " + why +
        " (use a number of simulated seconds, or with s, m, h or d: 600s, 90m, 5h, 2d)");
  };
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.front()))) text.remove_prefix(1);
  while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.remove_suffix(1);
  if (text.empty()) throw bad("is empty");
  double mult = 1;
  switch (text.back()) {
    case 's':
      mult = 1;
      text.remove_suffix(1);
      break;
    case 'm':
      mult = 60;
      text.remove_suffix(1);
      break;
    case 'h':
      mult = 3600;
      text.remove_suffix(1);
      break;
    case 'd':
      mult = 86400;
      text.remove_suffix(1);
      break;
    default:
      break;
  }
  double v = 0;
  const char* b = text.data();
  const char* e = b + text.size();
  auto [p, ec] = std::from_chars(b, e, v);
  if (text.empty() || ec != std::errc() || p != e) throw bad("is not a duration");
  if (!std::isfinite(v)) throw bad("is not finite");
  if (!(v > 0)) throw bad("must be more than zero");
  const double s = v * mult;
  if (!std::isfinite(s)) throw bad("is too large");
  return s;
}

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds)) return "?";
  if (seconds < 0) seconds = 0;
  char buf[64];
  if (seconds < 60)
    std::snprintf(buf, sizeof buf, "%.0f s", seconds);
  else if (seconds < 3600)
    std::snprintf(buf, sizeof buf, "%d min %02d s", int(seconds / 60), int(seconds) % 60);
  else if (seconds < 86400)
    std::snprintf(buf, sizeof buf, "%d h %02d min", int(seconds / 3600), int(seconds / 60) % 60);
  else
    std::snprintf(buf, sizeof buf, "%d d %02d h", int(seconds / 86400), int(seconds / 3600) % 24);
  return buf;
}

}  // namespace modloco::optim
