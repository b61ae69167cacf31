// modloco sweep: the Cartesian product of listed parameters x repetitions (docs/sweeps.md), on local worker
// processes or, under mpirun/srun, on MPI ranks; resumable, with the same aggregate whatever the scheduling.
#include <sched.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <optional>

#include "commands.hpp"
#include "modloco/sweep.hpp"

namespace modloco::cli {

namespace {

volatile sig_atomic_t g_stop = 0;
void on_sweep_signal(int) {
  g_stop = 1;
}

struct SweepFlags {
  std::string config;
  std::string out;
  unsigned jobs = 0;
  bool no_plot = false;
};

unsigned cpu_count() {
  cpu_set_t set;
  if (sched_getaffinity(0, sizeof set, &set) == 0) return static_cast<unsigned>(std::max(1, CPU_COUNT(&set)));
  return 1;
}

std::string hms(double s) {
  const long t = std::lround(std::max(0.0, s));
  char buf[32];
  std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  return buf;
}

std::string describe_run(const SweepDesign& d, std::uint64_t run) {
  const SweepRun r = sweep_run(d, run);
  std::string t = "run " + std::to_string(run) + " (setting " + std::to_string(r.setting);
  const auto c = d.coordinates(r.setting);
  for (std::size_t a = 0; a < d.axes.size(); ++a)
    t += (a ? ", " : ": ") + d.axes[a].key + " = " + d.axes[a].values[c[a]];
  return t + "; repetition " + std::to_string(r.repetition) + ", seed " + std::to_string(r.seed) + ")";
}

int run(const SweepFlags& o) {
  std::optional<MpiSession> mpi;
  if (!join_mpi("sweep", mpi)) return kExitBadInput;
  const bool distributed = mpi && mpi->size() > 1;
  const unsigned jobs = o.jobs ? o.jobs : (distributed ? 1 : cpu_count());
  if (distributed && mpi->rank() > 0) return mpi->serve(run_sweep_task, jobs);

  const SweepDesign d = load_sweep(find_input(o.config, "--config", "sweeps", ".toml"));
  SweepStore store(o.out, d);
  for (const auto& n : store.notes()) std::cerr << "modloco: sweep: note: " << n << "\n";

  std::vector<std::unique_ptr<FarmBackend>> owned;
  owned.push_back(make_process_backend(run_sweep_task, jobs));
  if (distributed) owned.push_back(mpi->workers(jobs));
  std::vector<FarmBackend*> backends;
  std::size_t slots = 0;
  for (auto& b : owned) {
    backends.push_back(b.get());
    slots += b->capacity();
  }
  const std::size_t todo = d.runs() - store.done_count();
  std::cerr << "modloco: sweep " << d.fingerprint << ": " << d.runs() << " runs (" << d.settings()
            << " settings x " << d.repetitions << "), " << store.done_count() << " already recorded, " << todo
            << " to do on " << slots
            << (distributed ? " slots over " + std::to_string(mpi->size()) + " MPI ranks"
                            : " local worker processes")
            << "\n";

  struct sigaction sa {};
  sa.sa_handler = on_sweep_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  Progress progress("sweep");
  const bool tty = isatty(2) != 0;
  const auto t0 = std::chrono::steady_clock::now();
  auto last_log = t0;
  modloco::SweepOptions so;
  so.plots = !o.no_plot;
  so.stop = [] { return g_stop != 0; };
  so.progress = [&](const SweepProgress& p) {
    if (p.todo == 0) return;
    const double f = static_cast<double>(p.done) / static_cast<double>(p.todo);
    char detail[96];
    std::snprintf(detail, sizeof detail, "%zu/%zu runs recorded, %zu running", p.recorded, p.runs, p.running);
    progress.update(f, detail);
    const auto now = std::chrono::steady_clock::now();
    if (!tty && (now - last_log > std::chrono::seconds(60) || p.done == p.todo) && p.done > 0) {
      last_log = now;
      const double el = std::chrono::duration<double>(now - t0).count();
      std::cerr << "modloco: sweep: " << p.recorded << "/" << p.runs << " runs recorded, elapsed " << hms(el)
                << ", ETA " << hms(el * (1 - f) / f) << "\n";
    }
  };
  const SweepOutcome r = run_sweep(d, store, backends, so);
  progress.done();
  signal(SIGINT, SIG_DFL);
  signal(SIGTERM, SIG_DFL);

  const std::size_t recorded = store.done_count();
  std::printf("sweep %s: %zu of %zu runs recorded (%zu now, %zu before)%s\n", d.fingerprint.c_str(), recorded,
              d.runs(), r.done, r.already,
              r.exploded
                  ? (", " + std::to_string(r.exploded) + " flagged exploded (left out of the means)").c_str()
                  : "");
  std::printf("wrote %s/runs.jsonl, aggregate.csv", o.out.c_str());
  for (const auto& f : r.figures) std::printf(", %s.png/.svg", f.c_str());
  std::printf("\n");
  if (!r.gnuplot_ok)
    std::cerr << "modloco: sweep: note: gnuplot failed; the .gp and .dat files are in " << o.out << "\n";
  if (r.interrupted) {
    std::cerr << "modloco: sweep: interrupted" << (r.lost.empty() ? "" : "; lost in flight:") << "\n";
    for (const auto& l : r.lost)
      std::cerr << "modloco: sweep:   " << describe_run(d, l.id) << ": " << l.output << "\n";
    std::cerr << "modloco: sweep: rerun the same command to resume (" << recorded << " of " << d.runs()
              << " runs are safe in runs.jsonl)\n";
    if (distributed) mpi->abort(kExitFailed);
    return kExitFailed;
  }
  if (!r.lost.empty()) {
    for (const auto& l : r.lost)
      std::cerr << "modloco: sweep: " << describe_run(d, l.id) << " lost on " << l.where << ": " << l.output
                << "\n";
    std::cerr << "modloco: sweep: stopped handing out runs after that; " << recorded << " of " << d.runs()
              << " runs are recorded; rerun the same command to resume\n";
    return kExitFailed;
  }
  return kExitOk;
}

}  // namespace

void add_sweep_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<SweepFlags>();
  auto* cmd =
      app.add_subcommand("sweep", "a parameter sweep: every combination x repetitions (docs/sweeps.md)");
  cmd->add_option("--config", o->config, "sweep file (TOML), or a shipped sweep by name, e.g. docking-fig2")
      ->required()
      ->type_name("FILE|NAME");
  cmd->add_option("--out", o->out, "output folder; rerun into it to resume")->required();
  cmd->add_option(
         "--jobs", o->jobs,
         "worker processes (per MPI rank under mpirun); default: the CPUs available, 1 per rank under MPI")
      ->check(CLI::Range(1u, 4096u));
  cmd->add_flag("--no-plot", o->no_plot, "skip the figures");
  cmd->callback([&action, o] { action = [o] { return run(*o); }; });
}

}  // namespace modloco::cli
