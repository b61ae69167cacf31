// A sweep invocation: hand the missing runs to the farm, record each as it comes, aggregate and plot.
#include <chrono>

#include "modloco/sweep.hpp"

namespace modloco {

SweepOutcome run_sweep(const SweepDesign& d, SweepStore& store, const std::vector<FarmBackend*>& backends,
                       const SweepOptions& o) {
  SweepOutcome out;
  out.runs = d.runs();
  out.already = store.done_count();
  std::vector<FarmTask> tasks;
  for (std::uint64_t i = 0; i < d.runs(); ++i)
    if (!store.done(i)) tasks.push_back({i, sweep_task_input(d, sweep_run(d, i))});

  using clock = std::chrono::steady_clock;
  auto last_aggregate = clock::now();
  SweepProgress p{0, tasks.size(), store.done_count(), d.runs(), 0};
  auto running = [&] {
    std::size_t n = 0;
    for (const FarmBackend* b : backends) n += b->running();
    return n;
  };
  if (o.progress) o.progress(p);
  const FarmOutcome f = run_farm(
      tasks, backends,
      [&](const FarmResult& r) {
        store.append(encode_sweep_record(d, sweep_run(d, r.id), r.output, r.where));
        ++out.done;
        if (clock::now() - last_aggregate > std::chrono::duration<double>(o.aggregate_interval)) {
          store.write_aggregate();
          last_aggregate = clock::now();
        }
        if (o.progress) {
          p.done = out.done;
          p.recorded = store.done_count();
          p.running = running();
          o.progress(p);
        }
      },
      o.stop);
  out.lost = f.lost;
  out.interrupted = f.interrupted;
  for (const SweepRecord* r : store.records()) out.exploded += r->exploded ? 1 : 0;
  store.write_aggregate();
  if (o.plots) out.figures = store.write_plots(&out.gnuplot_ok);
  return out;
}

}  // namespace modloco
