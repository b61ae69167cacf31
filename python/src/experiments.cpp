// The experiments of modloco/experiments.hpp (and learning, sweeps) for Python: thin calls that build the same
// settings the command line builds, run without the GIL, and hand back what the library returns. The package
// (python/modloco/__init__.py) adds the file readers (logs, runs.jsonl) and the shipped presets by name.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "modloco/assembly.hpp"
#include "modloco/config.hpp"
#include "modloco/cpg/gaits.hpp"
#include "modloco/experiments.hpp"
#include "modloco/files.hpp"
#include "modloco/learn.hpp"
#include "modloco/optim/gait_problem.hpp"
#include "modloco/parallel.hpp"
#include "modloco/results.hpp"
#include "modloco/sweep.hpp"

namespace modloco::python {

using namespace pybind11::literals;

namespace {

// Ctrl-C in Python: a progress call raises KeyboardInterrupt through the run (nothing half-written: results are
// written atomically at the end)
void check_signals() {
  py::gil_scoped_acquire gil;
  if (PyErr_CheckSignals() != 0) throw py::error_already_set();
}

// a budget given as seconds or as the command line's text ("600s", "20m"); `option` names it in errors
double budget_arg(const py::object& b, const char* option) {
  if (py::isinstance<py::str>(b)) {
    const std::string text = b.cast<std::string>();
    try {
      return optim::parse_budget(text);
    } catch (const std::invalid_argument& e) {
      throw ConfigError(option, 0, text, e.what());
    }
  }
  const double s = b.cast<double>();
  if (!(s > 0)) throw ConfigError(option, 0, std::to_string(s), "a budget must be a positive number of seconds");
  return s;
}

py::array_t<double> genes_array(const std::vector<double>& g) {
  return py::array_t<double>(static_cast<py::ssize_t>(g.size()), g.data());
}

py::dict evaluation_dict(const Evaluation& e) {
  py::dict d("distance"_a = e.distance,
             "fitness"_a = e.fitness,
             "rejected"_a = e.rejected,
             "accepted"_a = !e.rejected,
             "reason"_a = e.reason,
             "sim_seconds"_a = e.sim_seconds,
             "max_rise"_a = e.max_rise,
             "max_vertical_speed"_a = e.max_vertical_speed,
             "max_airborne"_a = e.max_airborne,
             "max_depth"_a = e.max_depth,
             "max_joint_excess"_a = e.max_joint_excess,
             "max_dock_gap"_a = e.max_dock_gap,
             "solver_messages"_a = e.solver_messages);
  py::list finer;
  for (const auto& f : e.finer_runs) {
    py::dict r("step"_a = f.step,
               "distance"_a = f.distance);
    finer.append(r);
  }
  d["finer_runs"] = finer;
  d["pretest_peak"] = e.pretest_peak;
  d["pretest_growth"] = e.pretest_growth;
  d["pretest_phase_error"] = e.pretest_phase_error;
  return d;
}

py::dict assemble_py(const py::object& scenario, const py::object& out, const std::string& load, bool plot,
                     bool record, double record_fps, const py::object& progress) {
  const Scenario s = scenario_arg(scenario);
  auto report = [&](double fraction, double time, double until, std::size_t docks) {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();
    if (!progress.is_none()) progress(fraction, time, until, docks);
  };
  py::dict d;
  if (out.is_none()) {
    // no files: the same world and run as assemble() makes, and the metrics.json it would write
    std::unique_ptr<World> w = make_assembly_world(s);
    std::string json;
    {
      py::gil_scoped_release nogil;
      World& world = *w;
      const AssemblyRun run = run_assembly(world, s.assembly.time, [&](double f) {
        report(f, world.time(), s.assembly.time, world.docks().size());
      });
      world.canonicalise();
      json = assembly_metrics_json(s, world, run);
    }
    d["metrics"] = json_loads(json);
    d["world"] = py::cast(std::move(w));
    return d;
  }
  AssembleSettings a;
  a.scenario = s;
  a.out = py::str(out).cast<std::string>();
  a.load = load;
  a.plot = plot;
  if (record) a.record = RecordSettings{.fps = record_fps};
  std::vector<std::string> notes;
  AssembleResult r;
  {
    py::gil_scoped_release nogil;
    r = assemble(
        a, [&](const AssembleProgress& p) { report(p.fraction, p.time, p.until, p.docks); },
        [&](const std::string& text) { notes.push_back(text); });
  }
  d["metrics"] = json_loads(read_file(a.out / "metrics.json"));
  d["plotted"] = r.plotted;
  d["recorded"] = r.recorded;
  d["notes"] = notes;
  return d;
}

py::dict gaits_py(const py::object& scenario, const py::object& out, unsigned threads, bool plot) {
  GaitsSettings g;
  g.scenario = scenario_arg(scenario);
  std::string json;
  py::dict d;
  if (out.is_none()) {
    py::gil_scoped_release nogil;
    cpg::validate_gaits(g.scenario);
    json = cpg::gaits_json(g.scenario, cpg::run_gaits(g.scenario, threads, [](double) { check_signals(); }));
  } else {
    g.out = py::str(out).cast<std::string>();
    g.threads = threads;
    g.plot = plot;
    GaitsExperiment r;
    {
      py::gil_scoped_release nogil;
      r = gaits_experiment(g, [](double) { check_signals(); });
    }
    json = read_file(g.out / "transitions.json");
    d["wall_seconds"] = r.wall_seconds;
    d["plotted"] = r.plotted;
  }
  d["transitions"] = json_loads(json);
  return d;
}

py::dict run_dict(const optim::RunResult& r) {
  py::dict d;
  d["status"] = r.status == optim::RunStatus::complete      ? "complete"
                : r.status == optim::RunStatus::interrupted ? "interrupted"
                                                             : "stalled";
  d["resumed"] = r.resumed;
  d["steps"] = r.steps;
  d["evaluations"] = r.evaluations;
  d["sim_seconds"] = r.sim_seconds;
  d["best_genes"] = genes_array(r.best_genes);
  py::dict best;  // the optimiser's record of it; evaluate() of best.json gives every honesty check
  best["fitness"] = r.best.fitness;
  best["info"] = r.best.info;
  best["sim_seconds"] = r.best.sim_seconds;
  d["best"] = best;
  d["best_at_evaluation"] = r.best_at_evaluation;
  d["best_at_seconds"] = r.best_at_seconds;
  d["plotted"] = r.plotted;
  return d;
}

py::dict optimise_py(const std::string& group, const py::object& scenario, const std::string& out,
                     const std::string& algo, const py::object& budget, std::uint64_t seed,
                     const std::string& encoding, const std::map<std::string, std::string>& options, unsigned jobs,
                     bool resume, const std::vector<double>& initial, const py::object& progress,
                     const std::string& budget_stop) {
  OptimiseSettings o;
  o.scenario = scenario_arg(scenario);
  o.group = group;
  o.encoding = optim::default_encoding(algo);
  if (!encoding.empty()) {
    try {
      o.encoding = parse_encoding(encoding);
    } catch (const std::invalid_argument& e) {
      throw ConfigError("encoding", 0, encoding, e.what());
    }
  }
  o.optimiser.algo = algo;
  o.optimiser.seed = seed;
  o.optimiser.budget_seconds = budget_arg(budget, "budget");
  try {
    o.optimiser.budget_stop = optim::parse_budget_stop(budget_stop);
  } catch (const std::invalid_argument& e) {
    throw ConfigError("budget_stop", 0, budget_stop, e.what());
  }
  o.optimiser.options = options;
  o.optimiser.initial = initial;
  o.out = out;
  o.resume = resume;
  o.jobs = jobs;
  OptimiseResult r;
  {
    py::gil_scoped_release nogil;
    r = optimise_gait(o, [&](const optim::Progress& p) {
      if (progress.is_none()) return;
      py::gil_scoped_acquire gil;
      py::dict d("fraction"_a = p.fraction,
                 "step"_a = p.step,
                 "evaluations"_a = p.evaluations,
                 "sim_seconds"_a = p.sim_seconds,
                 "best_fitness"_a = p.best_fitness,
                 "current_fitness"_a = p.current_fitness);
      progress(d);
    });
  }
  py::dict d = run_dict(r.run);
  d["group_modules"] = r.group_modules;
  d["genes"] = r.genes;
  d["slots"] = r.slots;
  return d;
}

py::dict evaluate_py(const std::string& params, const std::string& group, const py::object& overrides,
                     const std::string& shipped_groups) {
  EvaluateSettings e;
  e.params = params;
  e.group = group;
  // the overrides go over the scenario the gait was learned in, as the command line's --set does
  if (!overrides.is_none()) {
    const py::dict over = overrides.cast<py::dict>();
    e.scenario = [over](Scenario learned) {
      py::gil_scoped_acquire gil;
      apply_dict(learned, over);
      validate(learned);
      return learned;
    };
  }
  if (!shipped_groups.empty())
    e.shipped_group = [shipped_groups](const std::string& name) {
      namespace fs = std::filesystem;
      std::error_code ec;
      // as the command line's presets: the shipped gaits name their group data/groups/<name>.json
      fs::path n(name);
      if (n.parent_path() == fs::path("data") / "groups") n = n.filename();
      if (n.has_parent_path()) return std::string();
      for (const fs::path& p : {fs::path(shipped_groups) / n, fs::path(shipped_groups) / (n.string() + ".json")})
        if (fs::is_regular_file(p, ec)) return p.string();
      return std::string();
    };
  EvaluateResult r;
  {
    py::gil_scoped_release nogil;
    r = evaluate_saved_gait(e);
  }
  py::dict d = evaluation_dict(r.evaluation);
  d["scenario"] = r.scenario;
  return d;
}

py::dict evaluate_genes_py(const std::string& group, const std::vector<double>& genes, const std::string& encoding,
                           const py::object& scenario) {
  const Scenario s = scenario_arg(scenario);
  Encoding e;
  try {
    e = parse_encoding(encoding);
  } catch (const std::invalid_argument& err) {
    throw ConfigError("encoding", 0, encoding, err.what());
  }
  const WorldState g = optim::load_gait_group(group, s);
  Evaluation ev;
  {
    py::gil_scoped_release nogil;
    ev = evaluate_genes(s, g, e, genes);
  }
  return evaluation_dict(ev);
}

py::dict learn_py(const std::string& group, const py::object& scenario, const std::string& out,
                  const std::string& method, const py::object& time, const LearnSettings& base, bool resume,
                  const py::object& progress) {
  const Scenario s = scenario_arg(scenario);
  LearnSettings ls = base;
  try {
    ls.method = parse_learn_method(method);
  } catch (const std::invalid_argument& e) {
    throw ConfigError("method", 0, method, e.what());
  }
  const double budget = budget_arg(time, "time");
  if (const std::string why = ls.problem(); !why.empty())
    throw ConfigError("learn", 0, why.substr(0, why.find(':')), why.substr(why.find(':') + 2));
  const WorldState g = optim::load_gait_group(group, s);
  LearnResult r;
  {
    py::gil_scoped_release nogil;
    r = run_learning(s, g, group, ls, budget, out, resume, [&](const LearnStep& step) {
      py::gil_scoped_acquire gil;
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();
      if (progress.is_none()) return true;
      py::dict d("window"_a = step.window,
                 "time"_a = step.time,
                 "best"_a = step.best,
                 "reward"_a = step.result->reward,
                 "verdict"_a = step.result->verdict);
      const py::object keep = progress(d);
      return keep.is_none() || keep.cast<bool>();
    });
  }
  py::dict d("windows"_a = r.windows,
             "time"_a = r.time,
             "best"_a = r.best,
             "best_genes"_a = genes_array(r.best_genes),
             "final_genes"_a = genes_array(r.final_genes),
             "finished"_a = r.finished,
             "resumed"_a = r.resumed);
  return d;
}

py::list sweep_rows(const std::vector<const SweepRecord*>& records) {
  py::list rows;
  for (const SweepRecord* r : records) rows.append(json_loads(r->line));
  return rows;
}

py::dict sweep_py(const std::string& config, const std::string& out, unsigned jobs, bool plot,
                  const py::object& progress) {
  const SweepDesign d = load_sweep(config);
  SweepStore store(out, d);
  const std::unique_ptr<FarmBackend> local = make_process_backend(run_sweep_task, jobs);
  SweepOptions so;
  so.plots = plot;
  bool interrupted = false;
  so.stop = [&] {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) {
      PyErr_Clear();  // Ctrl-C: stop handing out runs; what is recorded stays, a rerun resumes
      interrupted = true;
    }
    return interrupted;
  };
  if (!progress.is_none())
    so.progress = [&](const SweepProgress& p) {
      py::gil_scoped_acquire gil;
      progress(p.recorded, p.runs);
    };
  SweepOutcome r;
  {
    py::gil_scoped_release nogil;
    r = run_sweep(d, store, {local.get()}, so);
  }
  py::dict res("fingerprint"_a = d.fingerprint,
               "runs"_a = r.runs,
               "already"_a = r.already,
               "done"_a = r.done,
               "exploded"_a = r.exploded,
               "interrupted"_a = r.interrupted,
               "lost"_a = r.lost.size(),
               "figures"_a = r.figures,
               "notes"_a = store.notes(),
               "rows"_a = sweep_rows(store.records()));
  return res;
}

// the lines of a sweep's runs.jsonl that check (decode_sweep_record), against the sweep file that made them
py::list read_sweep_py(const std::string& config, const std::string& runs) {
  const SweepDesign d = load_sweep(config);
  std::vector<SweepRecord> kept;
  const std::string text = read_file(runs, kNoInputLimit);
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    if (auto rec = decode_sweep_record(d, text.substr(start, end - start))) kept.push_back(*rec);
    start = end + 1;
  }
  std::sort(kept.begin(), kept.end(), [](const SweepRecord& a, const SweepRecord& b) { return a.run < b.run; });
  std::vector<const SweepRecord*> ptrs;
  for (const auto& k : kept) ptrs.push_back(&k);
  return sweep_rows(ptrs);
}

}  // namespace

void bind_experiments(py::module_& m) {
  m.def("_assemble", &assemble_py, py::arg("scenario"), py::arg("out"), py::arg("load"), py::arg("plot"),
        py::arg("record"), py::arg("record_fps"), py::arg("progress"));
  m.def("_gaits", &gaits_py, py::arg("scenario"), py::arg("out"), py::arg("threads"), py::arg("plot"));
  m.def("_optimise", &optimise_py, py::arg("group"), py::arg("scenario"), py::arg("out"), py::arg("algo"),
        py::arg("budget"), py::arg("seed"), py::arg("encoding"), py::arg("options"), py::arg("jobs"),
        py::arg("resume"), py::arg("initial"), py::arg("progress"), py::arg("budget_stop"));
  m.def("_evaluate", &evaluate_py, py::arg("params"), py::arg("group"), py::arg("overrides"),
        py::arg("shipped_groups"));
  m.def("_evaluate_genes", &evaluate_genes_py, py::arg("group"), py::arg("genes"), py::arg("encoding"),
        py::arg("scenario"));
  m.def("_learn", &learn_py, py::arg("group"), py::arg("scenario"), py::arg("out"), py::arg("method"),
        py::arg("time"), py::arg("settings"), py::arg("resume"), py::arg("progress"));
  m.def("_sweep", &sweep_py, py::arg("config"), py::arg("out"), py::arg("jobs"), py::arg("plot"), py::arg("progress"));
  m.def("_read_sweep", &read_sweep_py, py::arg("config"), py::arg("runs"));

  py::class_<LearnSettings>(m, "LearnSettings", "the settings of an on-line learning run that are not in the Scenario")
      .def(py::init<>(), "the command line's defaults")
      .def_readwrite("seed", &LearnSettings::seed, "seed of every random stream")
      .def_readwrite("window", &LearnSettings::window,
                     "each parameter set is measured over this time after its blend (s)")
      .def_readwrite("reward_time", &LearnSettings::reward_time, "rewards are distances scaled to this time (s)")
      .def_readwrite("sigma", &LearnSettings::sigma, "random: a gene's step, share of its range (1)")
      .def_readwrite("gain", &LearnSettings::gain, "spsa: gene step per unit of estimated gradient")
      .def_readwrite("perturbation", &LearnSettings::perturbation, "spsa: probe size, share of a gene's range (1)")
      .def_readwrite("max_step", &LearnSettings::max_step, "spsa: largest step of a gene per iteration (1)")
      .def_readwrite("window_step_checks", &LearnSettings::window_step_checks,
                     "finer-step re-runs of every window (h/2, h/4, ...)")
      .def_readwrite("remeasure", &LearnSettings::remeasure,
                     "random: every remeasure-th window runs the best point again (0: never; as --remeasure)")
      .def_readwrite("restart", &LearnSettings::restart,
                     "random: a fresh point after this many windows without a new best point (0: never)")
      .def_readwrite("start_amplitude", &LearnSettings::start_amplitude,
                     "start and restart points draw their amplitude genes in [start_amplitude, 1]")
      .def_property(
          "verify", [](const LearnSettings& ls) { return std::string(to_string(ls.verify)); },
          [](LearnSettings& ls, const std::string& v) {
            try {
              ls.verify = parse_learn_verify(v);
            } catch (const std::invalid_argument& e) {
              throw ConfigError("verify", 0, v, e.what());
            }
          },
          "the from-rest check of a candidate best: 'off', 'best' (default) or 'learner' (as --verify)");

  py::class_<MovingGroup>(m, "MovingGroup", R"(A stood group that keeps moving, driven by its C++ harmonic
oscillators at full speed (the physics of modloco.learn; docs/learning.md). Genes are harmonic genes in [0, 1].)")
      .def(py::init([](const std::string& group, const py::object& scenario) {
             const Scenario s = scenario_arg(scenario);
             return std::make_unique<MovingGroup>(s, optim::load_gait_group(group, s));
           }),
           py::arg("group"), py::arg("scenario") = py::none(),
           "load a group file (or any world file: its largest group), stand it and let it settle")
      .def(
          "run_window",
          [](MovingGroup& g, const std::vector<double>& genes, double window, double reward_time, int step_checks) {
            WindowResult r;
            {
              py::gil_scoped_release nogil;
              r = g.run_window(genes, window, reward_time, step_checks);
            }
            py::dict d = evaluation_dict(r.measures);
            d["distance"] = r.distance;
            d["reward"] = r.reward;
            d["verdict"] = r.verdict;
            d["restored"] = r.restored;
            return d;
          },
          py::arg("genes"), py::arg("window") = 10.0, py::arg("reward_time") = 20.0, py::arg("step_checks") = 1,
          "blend to `genes` over locomotion.transition, then measure over `window` (s): distance (m), reward (m per "
          "reward_time), verdict ('' or the honesty check that fired) and the checks' measures")
      .def_property_readonly("genes", &MovingGroup::genes, "harmonic genes of the group")
      .def_property_readonly("world", &MovingGroup::world, py::return_value_policy::reference_internal,
                             "the group's World (read it; do not step it)");
}

}  // namespace modloco::python
