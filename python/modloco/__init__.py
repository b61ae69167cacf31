"""modloco: self-assembling modular robots and the self-organisation of their locomotion, from Python.

The C++ library (modloco._core) does the work; this package adds the shipped presets by name and the readers of
the files the experiments write (logs, runs.jsonl) as numpy arrays. SI units unless a name says otherwise (lengths
in m, angles in rad, time in s). docs/python.md and docs/tutorial.md show it in use.

    import modloco
    r = modloco.assemble({"assembly.modules": 6, "assembly.time": 5, "assembly.seed": 7})
    r["metrics"]["docks"], r["world"].bodies()["position"].shape
"""
import csv
import os

# numpy is imported where arrays are made, so that `import modloco` works in an interpreter without it (the arrays
# then fail with numpy's ImportError)
from ._core import (  # noqa: F401  (re-exported)
    __version__,
    BodyState,
    ConfigError,
    Controller,
    Controls,
    Face,
    LearnSettings,
    Mode,
    MovingGroup,
    Observation,
    OutputDirError,
    Part,
    Scenario,
    World,
    WorldFileError,
    parameters,
)
from . import _core

__all__ = [
    "__version__", "BodyState", "ConfigError", "Controller", "Controls", "Face", "LearnSettings", "Mode",
    "MovingGroup", "Observation", "OutputDirError", "Part", "Scenario", "World", "WorldFileError", "parameters",
    "preset", "assemble", "gaits", "optimise", "evaluate", "evaluate_genes", "learn", "sweep", "read_sweep",
    "read_log",
]

_DATA = os.path.join(os.path.dirname(__file__), "data")
_EXT = {"groups": ".json", "gaits": ".json", "sweeps": ".toml"}


def preset(kind, name):
    """The path of a shipped preset: kind 'groups', 'gaits' or 'sweeps', name as the command line takes it
    ('chain4', 'chain4-network-1m', 'tiny'). A path that exists is returned as it is. Raises ConfigError when
    there is no such file nor preset, listing the presets."""
    if os.path.exists(name):
        return name
    folder = os.path.join(_DATA, kind)
    for candidate in (os.path.join(folder, name), os.path.join(folder, name + _EXT[kind])):
        if os.path.isfile(candidate):
            return candidate
    names = sorted(os.path.splitext(f)[0] for f in os.listdir(folder)) if os.path.isdir(folder) else []
    raise ConfigError(f"{name}: cannot read: no such file, nor a shipped {kind[:-1]} (shipped: {', '.join(names)})")


def read_log(path):
    """A CSV log (log.csv of optimise or learn, metrics.csv of assemble) as a dict of numpy arrays, one per column;
    a column that is not numeric stays a list of strings."""
    import numpy as np
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    if not rows:
        return {}
    header, body = rows[0], rows[1:]
    out = {}
    for i, name in enumerate(header):
        column = [r[i] if i < len(r) else "" for r in body]
        try:
            out[name] = np.array([float(v) if v != "" else np.nan for v in column])
        except ValueError:
            out[name] = column
    return out


def _series_arrays(metrics):
    import numpy as np
    metrics["series"] = {k: np.asarray(v) for k, v in metrics["series"].items()}
    return metrics


def assemble(scenario=None, out=None, load=None, plot=True, record=False, record_fps=30.0, progress=None):
    """An assembly run (`modloco assemble`): scenario.assembly.modules modules wander for assembly.time seconds
    and dock.

    scenario: a Scenario, a dict of parameters (as --set) or None (the defaults).
    out: a folder: the same files as the command line (world.json, metrics.json, metrics.csv, metrics.png/.svg with
      `plot`, trajectory.mlt with `record` at `record_fps` frames per simulated second). None: nothing is written
      and the result holds the World ('world') to read or save.
    load: a world file to continue for assembly.time more seconds (needs `out`, as --load).
    progress: called as progress(fraction, time (s), until (s), docks) while it runs.
    Returns a dict: 'metrics' (metrics.json as Python objects, its 'series' as numpy arrays), and with `out`
    'plotted', 'recorded', 'notes'. Ctrl-C raises KeyboardInterrupt (no file is written then)."""
    if load is not None and out is None:
        raise ValueError("assemble: load= continues a world into a folder: give out= too")
    r = _core._assemble(scenario, None if out is None else os.fspath(out), "" if load is None else os.fspath(load),
                        plot, record, record_fps, progress)
    _series_arrays(r["metrics"])
    return r


def gaits(scenario=None, out=None, threads=0, plot=True):
    """The quadruped gait transitions (`modloco gaits`, seed §3.5; docs/oscillators.md) on `threads` threads
    (0: all cores; results do not depend on it). With `out`, the command line's files are written there.
    Returns {'transitions': transitions.json as Python objects} (and 'wall_seconds', 'plotted' with `out`)."""
    return _core._gaits(scenario, None if out is None else os.fspath(out), threads, plot)


def optimise(group, out, scenario=None, algo="sa", budget="600s", seed=1, encoding=None, options=None, jobs=1,
             resume=False, initial=None, progress=None, budget_stop="exact"):
    """Learn a gait for a group off-line (`modloco optimise`, docs/optimisers.md).

    group: a group file, any world file (its largest group) or a shipped group by name ('chain4').
    out: the folder of log.csv, best.json, checkpoint, progress.png.
    algo: 'sa', 'random', 'ga', 'ga-phase', 'cmaes', ... ; budget: simulated seconds (a number) or text ('20m').
    encoding: 'network', 'phase', 'harmonic' (None: the algorithm's default); options: {name: value} as --option.
    jobs: worker processes (results do not depend on it); initial: start genes in [0, 1].
    budget_stop: 'exact' stops at the budget, inside a step if need be; 'step' finishes the step (--budget-stop).
    progress: called with a dict (fraction, step, evaluations, sim_seconds, best_fitness, current_fitness).
    Returns the run (status, steps, evaluations, sim_seconds, best_genes, best: the evaluation with every honesty
    check, ...), 'log' (log.csv as arrays) and 'best_json' (best.json)."""
    import json
    r = _core._optimise(preset("groups", os.fspath(group)), scenario, os.fspath(out), algo, budget, seed,
                        encoding or "", {k: str(v) for k, v in (options or {}).items()}, jobs, resume,
                        list(initial) if initial is not None else [], progress, budget_stop)
    r["log"] = read_log(os.path.join(out, "log.csv"))
    with open(os.path.join(out, "best.json")) as f:
        r["best_json"] = json.load(f)
    return r


def evaluate(params, group=None, overrides=None):
    """Score a saved gait again with every honesty check (`modloco evaluate`): `params` is a best.json (or a shipped
    gait by name, 'chain4-network-1m'), `group` its group (None: the one best.json names), `overrides` a dict set
    over the scenario the gait was learned in (as --set). Returns the evaluation: distance (m), fitness, accepted,
    rejected, reason (the check that fired), each check's measure (max_rise (m), max_vertical_speed (m/s),
    max_airborne (s), max_depth (m), max_joint_excess (rad), max_dock_gap (m), solver_messages), the finer-step
    re-runs, the network pre-test's measures, and 'scenario' (the Scenario it ran in)."""
    return _core._evaluate(preset("gaits", os.fspath(params)), "" if group is None else preset("groups", group),
                           overrides, os.path.join(_DATA, "groups"))


def evaluate_genes(group, genes, encoding="harmonic", scenario=None):
    """One gait evaluation of `genes` (each in [0, 1]) read by `encoding` on a group (file or shipped name), with
    every honesty check; the same dict as evaluate() without 'scenario'."""
    return _core._evaluate_genes(preset("groups", os.fspath(group)), list(genes), encoding, scenario)


def learn(group, out, scenario=None, method="spsa", time="30m", resume=False, progress=None, **settings):
    """Learn a gait on-line while the group keeps moving (`modloco learn`, docs/learning.md).

    method: 'spsa' or 'random' (the seed's §4.2); time: simulated seconds (a number) or text ('30m').
    settings: the LearnSettings fields (seed, window (s), reward_time (s), sigma, gain, perturbation, max_step,
      window_step_checks, verify, remeasure, restart, start_amplitude), as the command line's options.
    progress: called after each window with a dict (window, time (s), best, reward, verdict); returning False
      stops the run there (resume=True continues it).
    Returns windows, time (s), best (m per reward_time), best_genes, final_genes, finished, resumed and 'log'
    (log.csv as arrays)."""
    ls = LearnSettings()
    for k, v in settings.items():
        if not hasattr(ls, k):
            raise ConfigError(f"learn: {k}: unknown setting (allowed: seed, window, reward_time, sigma, gain, "
                              "perturbation, max_step, window_step_checks, verify, remeasure, restart, "
                              "start_amplitude)")
        setattr(ls, k, v)
    r = _core._learn(preset("groups", os.fspath(group)), scenario, os.fspath(out), method, time, ls, resume,
                     progress)
    r["log"] = read_log(os.path.join(out, "log.csv"))
    return r


def sweep(config, out, jobs=None, plot=True, progress=None):
    """A parameter sweep (`modloco sweep`, docs/sweeps.md): every combination of a sweep file's values x its
    repetitions, on `jobs` local worker processes (None: the CPUs available), resumable into the same `out`.
    config: a sweep file or a shipped sweep by name ('tiny'). progress: called as progress(recorded, runs).
    Returns the outcome (runs, already, done, exploded, interrupted, lost, figures, notes) and 'rows': every
    recorded line of runs.jsonl as a dict, by run index."""
    if jobs is None:
        jobs = max(1, len(os.sched_getaffinity(0)))
    return _core._sweep(preset("sweeps", os.fspath(config)), os.fspath(out), jobs, plot, progress)


def read_sweep(out, config=None):
    """The rows of a sweep's runs.jsonl (every line that checks against the sweep file, by run index) as dicts;
    `config` is the sweep file (None: the copy the sweep keeps in `out`, sweep.toml)."""
    config = os.path.join(out, "sweep.toml") if config is None else preset("sweeps", os.fspath(config))
    return _core._read_sweep(config, os.path.join(out, "runs.jsonl"))


def rows_to_arrays(rows, keys=None):
    """A list of dicts (sweep rows) as {key: numpy array} over `keys` (None: the keys of the first row whose values
    are numbers); a row without a key gives NaN."""
    import numpy as np
    if not rows:
        return {}
    if keys is None:
        keys = [k for k, v in rows[0].items() if isinstance(v, (int, float)) and not isinstance(v, bool)]
    return {k: np.array([float(r.get(k, np.nan)) if r.get(k) is not None else np.nan for r in rows]) for k in keys}
