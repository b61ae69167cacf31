#!/bin/bash
# The benchmark of issue 4's "Done when": for each algorithm and seed, `modloco optimise` on the 4-module
# reference group, then the simulated time each run needed before its best honest gait covered 0.5 m and 1 m in
# the evaluation window (locomotion.eval_time, 20 s), the median over seeds, and a re-score of every best gait
# with `modloco evaluate`. Not a test: a harmonic gait (sa, random, cmaes) costs about 0.1 CPU second per simulated
# second, finer-step re-runs included; the GA encodings less, since the network pre-test rejects many gaits in 10 s.
#
# usage: bench/locomotion_race.sh run    [--modloco BIN] [--out DIR] [--budget 1h] [--seeds "1 2 3"]
#                                        [--algos "sa ga ga-phase random cmaes"] [--procs 2] [--group FILE]
#                                        [--set KEY=VALUE]... [--option K=V]... [--tag TAG]
#        bench/locomotion_race.sh report [--modloco BIN] [--out DIR] [--thresholds "0.5 1"] [--horizon 20m]
# `run` skips finished runs and resumes interrupted ones (stop it with SIGINT to the optimise processes and start it
# again with the same arguments); CPU seconds (user + sys, all sessions) go to DIR/ALGO-sSEED.cpu; runs go two at a
# time under `nice -n 10`, each with --jobs 1. `report` prints a Markdown table and writes DIR/report.md;
# --horizon reads every log only up to that simulated time (best and times to a distance), so that runs made
# with different budgets are compared over the same time; the re-score is still of each run's final best.json.
# --set passes a scenario key to every optimise run (repeatable); --tag names the runs ALGO+TAG-sSEED, so that
# runs of the same algorithm with other keys can share DIR and its report (bench/phase_genome_race.sh).
# `run` also samples each run's CPU seconds against its log.csv's length (DIR/ALGO-sSEED.cpulog), from which
# `report` gives the CPU time to each distance, its median, and the evaluations per core-hour of each algorithm.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
mode=${1:-}; shift || true
modloco=$here/build/modloco out=runs/locomotion_race budget=1h seeds="1 2 3"
algos="sa ga ga-phase random cmaes" procs=2 group=$here/data/groups/chain4.json thresholds="0.5 1" horizon=""
sets="" tag=""
while [ $# -gt 0 ]; do
  case $1 in
    --modloco) modloco=$2 ;; --out) out=$2 ;; --budget) budget=$2 ;; --seeds) seeds=$2 ;;
    --algos) algos=$2 ;; --procs) procs=$2 ;; --group) group=$2 ;; --thresholds) thresholds=$2 ;;
    --horizon) horizon=$2 ;; --set) sets="$sets --set $2" ;; --option) sets="$sets --option $2" ;;
    --tag) tag=+$2 ;;
    *) echo "locomotion_race.sh: unknown argument '$1' (see the usage line at the top)" >&2; exit 2 ;;
  esac
  shift 2
done
[ -x "$modloco" ] || { echo "locomotion_race.sh: no modloco at '$modloco' (--modloco BIN)" >&2; exit 2; }

one_run() {  # algo seed
  local dir=$out/$1$tag-s$2
  if [ -f "$dir/best.json" ] && grep -q '"status": "complete"' "$dir/best.json"; then return 0; fi
  local resume=""
  [ -f "$dir/checkpoint" ] && resume=--resume
  # the CPU seconds of earlier sessions of this run, so that DIR/ALGO-sSEED.cpulog stays cumulative
  local before
  before=$(awk 'NF == 2 && $1 ~ /^[0-9.]+$/ { s += $1 + $2 } END { printf "%.2f", s + 0 }' "$dir.cpu" 2>/dev/null ||
           echo 0)
  /usr/bin/time -a -f "%U %S" -o "$dir.cpu" nice -n 10 "$modloco" optimise --group "$group" --algo "$1" \
    --budget "$budget" --seed "$2" --jobs 1 --out "$dir" $resume $sets > "$dir.out" 2>&1 &
  local tpid=$! pid="" tick
  tick=$(getconf CLK_TCK)
  # every half second while it runs: the lines of its log.csv and its CPU seconds so far (user + sys of the optimise
  # process and its waited-for children, from /proc), one line "LINES CPU" when the line count has grown, so that
  # `report` can give the CPU time at which a distance was reached (to half a second of wall time)
  local last=-1
  while kill -0 "$tpid" 2> /dev/null; do
    [ -n "$pid" ] || pid=$(ps -o pid= --ppid "$tpid" | head -1 | tr -d ' ')
    if [ -n "$pid" ] && [ -r "/proc/$pid/stat" ] && [ -f "$dir/log.csv" ]; then
      local lines cpu
      lines=$(wc -l < "$dir/log.csv")
      cpu=$(awk -v t="$tick" -v b="$before" '{ sub(/^.*\) /, ""); printf "%.2f", b + ($12 + $13 + $14 + $15) / t }' \
            "/proc/$pid/stat" 2> /dev/null || true)
      if [ -n "$cpu" ] && [ "$lines" != "$last" ]; then echo "$lines $cpu" >> "$dir.cpulog"; last=$lines; fi
    fi
    sleep 0.5
  done
  wait "$tpid" || echo "locomotion_race.sh: $1 seed $2 failed, see $dir.out" >&2
  tail -2 "$dir.out" | head -1
}

case $mode in
  run)
    mkdir -p "$out"
    export -f one_run; export out modloco group budget sets tag
    # seed-major, so that an early stop still has every algorithm on the first seeds
    for s in $seeds; do for a in $algos; do echo "$a $s"; done; done |
      xargs -P "$procs" -L 1 bash -c 'one_run "$0" "$1"'
    ;;
  report)
    python3 - "$out" "$modloco" "$thresholds" "$horizon" <<'PY'
import csv, glob, json, os, re, statistics, subprocess, sys
out, modloco, thresholds = sys.argv[1], sys.argv[2], [float(t) for t in sys.argv[3].split()]
def seconds(text):  # 600s, 90m, 5h, or plain seconds; as modloco optimise --budget reads them
    m = re.fullmatch(r"([0-9.]+)([smh]?)", text.strip())
    if not m: sys.exit("locomotion_race.sh: --horizon '%s' is not a time such as 20m" % text)
    return float(m.group(1)) * {"": 1, "s": 1, "m": 60, "h": 3600}[m.group(2)]
horizon = seconds(sys.argv[4]) if sys.argv[4] else float("inf")
def fmt(s):
    return "%.0f min" % (s / 60) if s < 5400 else "%.1f h" % (s / 3600)
def censored_median(reached):
    """the median over runs of the time each reached a distance (None: never), a run that never reached it counting
    as beyond its budget (larger than any reached time; the lower middle of an even count), and how many did"""
    reached = list(reached)
    times = sorted(x if x is not None else float("inf") for x in reached)
    return statistics.median_low(times), sum(x is not None for x in reached)
runs = {}
for d in sorted(glob.glob(os.path.join(out, "*-s*"))):
    if not os.path.isdir(d) or not os.path.exists(os.path.join(d, "best.json")): continue
    algo, seed = re.match(r"(.*)-s(\d+)$", os.path.basename(d)).groups()
    best = json.load(open(os.path.join(d, "best.json")))
    rows = [r for r in csv.DictReader(open(os.path.join(d, "log.csv"))) if float(r["sim_seconds"]) <= horizon]
    reach, reach_cpu = {}, {}
    # DIR/ALGO-sSEED.cpulog (written by `run`): "LINES CPU" samples, CPU seconds when log.csv had LINES lines
    samples = [tuple(map(float, l.split())) for l in (open(d + ".cpulog").read().splitlines()
               if os.path.exists(d + ".cpulog") else []) if re.fullmatch(r"[0-9]+ [0-9.]+", l.strip())]
    for t in thresholds:  # the first logged step whose best so far is at least t (a step's end, not the evaluation)
        k = next((k for k, r in enumerate(rows) if float(r["best"]) >= t), None)
        reach[t] = float(rows[k]["sim_seconds"]) if k is not None else None
        # the first sample that saw that row (header + k + 1 lines); None without samples
        reach_cpu[t] = next((c for n, c in samples if n >= k + 2), None) if k is not None else None
    # a row that no sample saw (written in the run's last half second) gets the run's total CPU, below
    ev = subprocess.run([modloco, "evaluate", "--params", os.path.join(d, "best.json")], capture_output=True, text=True)
    m = re.search(r"^fitness (\S+)", ev.stdout, re.M)
    rescored = float(m.group(1)) if m else float("nan")
    # /usr/bin/time appends "user sys" per session (and a line of its own when the command failed or was killed)
    cpu = [float(x) for l in (open(d + ".cpu").read().splitlines() if os.path.exists(d + ".cpu") else [])
           if re.fullmatch(r"[0-9.]+ [0-9.]+", l.strip()) for x in l.split()]
    for t in thresholds:
        if reach[t] is not None and reach_cpu[t] is None and cpu: reach_cpu[t] = sum(cpu)
    best_h = max((float(r["best"]) for r in rows), default=0.0)  # the best so far at the horizon
    runs.setdefault(algo, []).append(dict(seed=int(seed), best=best["fitness"], best_h=best_h,
        budget=min(best["sim_seconds"], horizon), total=best["sim_seconds"],
        evals=best["evaluations"], status=best["status"], reach=reach, reach_cpu=reach_cpu, rescored=rescored,
        code=ev.returncode, cpulog=bool(samples),
        found=best["found_at"]["sim_seconds"], cpu=sum(cpu) if cpu else float("nan")))
lines = (["Logs read up to %s of simulated time." % fmt(horizon)] if horizon != float("inf") else []) + [
         "| algorithm | seeds | simulated per run | best distance per seed (m / 20 s) | " +
         " | ".join("to %g m: median (reached by)" % t for t in thresholds) + " | re-scored = logged | CPU per run |",
         "|---" * (6 + len(thresholds)) + "|"]
for algo in ["sa", "ga", "ga-phase", "random", "cmaes"] + sorted(set(runs) - {"sa", "ga", "ga-phase", "random", "cmaes"}):
    if algo not in runs: continue
    rs = sorted(runs[algo], key=lambda r: r["seed"])
    n = len(rs)
    cells = []
    for t in thresholds:
        med, k = censored_median(r["reach"][t] for r in rs)
        budget = min(r["budget"] for r in rs)
        cells.append("%s (%d of %d)" % (fmt(med) if med != float("inf") else "> " + fmt(budget), k, n))
    same = all(abs(r["rescored"] - r["best"]) <= 5e-7 for r in rs)
    lines.append("| `%s` | %s | %s | %s | %s | %s | %.0f s |" % (
        algo, ",".join(str(r["seed"]) for r in rs), fmt(statistics.median(r["budget"] for r in rs)),
        ", ".join("%.3f" % r["best_h"] for r in rs), " | ".join(cells),
        "yes" if same else "NO: " + ", ".join("%.6f vs %.6f" % (r["rescored"], r["best"]) for r in rs),
        statistics.median(r["cpu"] for r in rs)))
text = "\n".join(lines) + "\n"
print(text, end="")
detail = ["", "Each run's final best.json (not cut at the horizon):", "",
          "| run | best (m) | found at | simulated | evaluations | status | evaluate exit | CPU | evaluations per core-hour | "
          + " | ".join("CPU to %g m" % t for t in thresholds) + " |", "|---" * (9 + len(thresholds)) + "|"]
def cpu_cell(r, t):
    if r["reach"][t] is None: return "-"
    return "%.0f s" % r["reach_cpu"][t] if r["reach_cpu"][t] is not None else "?"
for algo, rs in sorted(runs.items()):
    for r in sorted(rs, key=lambda r: r["seed"]):
        detail.append("| %s seed %d | %.4f | %s | %s | %d | %s | %d | %.0f s | %.0f | %s |" % (
            algo, r["seed"], r["best"], fmt(r["found"]), fmt(r["total"]), r["evals"], r["status"], r["code"],
            r["cpu"], 3600 * r["evals"] / r["cpu"] if r["cpu"] > 0 else float("nan"),
            " | ".join(cpu_cell(r, t) for t in thresholds)))
for algo, rs in sorted(runs.items()):  # per algorithm: evaluations per core-hour over all its runs, and CPU medians
    ev_sum, cpu_sum = sum(r["evals"] for r in rs), sum(r["cpu"] for r in rs)
    parts = ["%s: %d evaluations in %.0f CPU s, %.0f per core-hour" % (algo, ev_sum, cpu_sum, 3600 * ev_sum / cpu_sum)]
    if all(r["cpulog"] for r in rs):
        for t in thresholds:  # censored median in CPU time, as the simulated-time one
            med, k = censored_median(r["reach_cpu"][t] if r["reach"][t] is not None else None for r in rs)
            parts.append("to %g m: CPU median %s (%d of %d)" % (t, "%.0f s" % med if med != float("inf") else
                         "> %.0f s" % min(r["cpu"] for r in rs), k, len(rs)))
    detail.append("")
    detail.append("- " + "; ".join(parts))
print("\n".join(detail))
open(os.path.join(out, "report.md"), "w").write(text + "\n".join(detail) + "\n")
PY
    ;;
  *) sed -n 8,11p "$0" >&2; exit 2 ;;
esac
