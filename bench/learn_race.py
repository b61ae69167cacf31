#!/usr/bin/env python3
"""On-line learning benchmark (issue 18, docs/learning.md): `modloco learn` on groups x methods x seeds, then a report
of the simulated time to an honest 0.5 m and 1 m per 20 s and the best distance, each best re-scored off-line.
Honest: with `learn --verify best|learner` (the default) a window counts only by the score it had from rest
(the `rest` column of log.csv, what `modloco evaluate` gives); with --verify off, by its honest on-line reward.

  bench/learn_race.py run    --modloco build/modloco --out runs/learn --groups chain4 chain8 --methods spsa random \
                             --seeds 1 2 3 4 5 --time 30m --procs 1
  bench/learn_race.py report --modloco build/modloco --out runs/learn

`run` skips finished runs and resumes interrupted ones (`--resume`), under `nice -n 10`; each run's CPU time (user +
sys of the learn process) goes to DIR/cpu_s. `--until R` stops a run (SIGTERM: at its next window boundary, with its
checkpoint) once an honest window has earned R m / 20 s, to save CPU when only the time to R is wanted; such a run
is marked done with the time it stopped, and its best distance is a lower bound. `report` reads every log.csv: the time to a distance is the simulated
time at the end of the first window whose honest reward reaches it; the median is over seeds, a run that never
reached it counting as longer than its budget. Each best.json is re-scored with `modloco evaluate` (default 20 s,
finer-step checks included).
"""
import argparse
import csv
import os
import statistics
import signal
import subprocess
import sys
import time as clock
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def reached(log, until):
    """the learning time (s) of the first honest window of log.csv whose reward is at least `until`, or None"""
    if until is None or not log.exists():
        return None
    return first_time(list(csv.DictReader(open(log))), until)


def run_one(modloco, out, group, method, seed, time, extra, until=None, nice=10):
    d = out / f"{group.replace('/', '_')}-{method}-s{seed}"  # study/s3-row1: one folder level, as report reads
    if (d / "done").exists():
        return d
    cmd = ["nice", "-n", str(nice), modloco, "learn", "--group", str(ROOT / "data/groups" / f"{group}.json"),
           "--method", method, "--seed", str(seed), "--time", time, "--out", str(d)] + extra
    if (d / "checkpoint").exists():
        cmd.append("--resume")
    log = out / f"{d.name}.stdout"
    with open(log, "w") as f:
        p = subprocess.Popen(cmd, stdout=f, stderr=subprocess.STDOUT)
        stopped = None
        while True:
            pid, status, ru = os.wait4(p.pid, os.WNOHANG)  # this child's own CPU time, whatever else runs
            if pid:
                break
            if stopped is None:
                stopped = reached(d / "log.csv", until)
                if stopped is not None:
                    p.send_signal(signal.SIGTERM)  # learn stops at the next window boundary, checkpoint written
            clock.sleep(2)
    p.returncode = os.waitstatus_to_exitcode(status)
    cpu = ru.ru_utime + ru.ru_stime
    p.stdout, p.stderr = log.read_text(), ""
    prev = float((d / "cpu_s").read_text()) if (d / "cpu_s").exists() else 0.0
    if d.exists():
        (d / "cpu_s").write_text(f"{prev + cpu:.1f}\n")
    if stopped is None:
        stopped = reached(d / "log.csv", until)
    if p.returncode == 0:
        (d / "done").write_text(p.stdout)
    elif stopped is not None:
        (d / "done").write_text(f"stopped by --until {until}: reached at {stopped:.1f} s\n{p.stdout}")
    else:
        sys.stderr.write(f"{d}: exit {p.returncode}\n{p.stdout}{p.stderr}")
    return d


def honest(r, reward):
    """the window of log row r reached `reward` honestly: with the from-rest check (a `rest` column, learn --verify
    best|learner) only by its from-rest score, as `modloco evaluate` would give it; without it, by its on-line reward"""
    if "rest" in r:
        return r["rest"] != "" and r["rest_verdict"] == "" and r["verdict"] == "" and float(r["rest"]) >= reward
    return float(r["reward"]) >= reward and r["verdict"] == ""


def first_time(rows, reward, counted=False):
    """learning time (s) at the end of the first window that reached `reward` honestly; counted: the finer-step
    re-runs' and from-rest checks' simulated time added (what --budget-counts-checks counts)"""
    for r in rows:
        if honest(r, reward):
            return float(r["time_s"]) + (float(r["checks_s"]) if counted else 0)
    return None


def rescore(modloco, genome):
    p = subprocess.run(["nice", "-n", "10", modloco, "evaluate", "--params", str(genome)], capture_output=True,
                       text=True)
    fit = next((float(l.split()[1]) for l in p.stdout.splitlines() if l.startswith("fitness ")), None)
    verdict = p.stdout.strip().splitlines()[-1] if p.stdout.strip() else p.stderr.strip()
    return fit, verdict


def fmt_median(times, n, budget_s):
    reached = [t for t in times if t is not None]
    if len(reached) * 2 <= n:
        return f"> {budget_s / 60:.0f} min ({len(reached)} of {n})"
    vals = sorted(t if t is not None else float("inf") for t in times)
    med = statistics.median_low(vals) if n % 2 == 0 else statistics.median(vals)
    return f"{med / 60:.1f} min ({len(reached)} of {n})"


def report(args):
    out = Path(args.out)
    groups = {}
    for d in sorted(out.iterdir()):
        if not (d / "log.csv").exists():
            continue
        group, method, seed = d.name.rsplit("-", 2)
        groups.setdefault((group, method), []).append(d)
    print("| group | method | seeds | best per seed (m / 20 s) | to 0.5 m: median (reached by) | "
          "to 1 m: median (reached by) | the same, re-runs counted: 0.5 m; 1 m | "
          "best re-scored off-line (m / 20 s, verdict) | CPU per run |")
    print("|---|---|---|---|---|---|---|---|---|")
    for (group, method), dirs in sorted(groups.items()):
        t05, t1, c05, c1, bests, offline, cpus = [], [], [], [], [], [], []
        budget = cbudget = 0
        for d in dirs:
            rows = list(csv.DictReader(open(d / "log.csv")))
            budget = max(budget, float(rows[-1]["time_s"]) if rows else 0)
            cbudget = max(cbudget, float(rows[-1]["time_s"]) + float(rows[-1]["checks_s"]) if rows else 0)
            t05.append(first_time(rows, 0.5))
            t1.append(first_time(rows, 1.0))
            c05.append(first_time(rows, 0.5, counted=True))
            c1.append(first_time(rows, 1.0, counted=True))
            bests.append(float(rows[-1]["best"]) if rows else 0)
            if (d / "best.json").exists():
                fit, verdict = rescore(args.modloco, d / "best.json")
                offline.append(f"{fit:.3f} ({'ok' if verdict == 'accepted' else verdict[:40]})")
            else:
                offline.append("none")
            if (d / "cpu_s").exists():
                cpus.append(float((d / "cpu_s").read_text()))
        cpu = f"{statistics.median(cpus):.0f} s" if cpus else "?"
        print(f"| {group} | {method} | {len(dirs)} | {', '.join(f'{b:.3f}' for b in bests)} | "
              f"{fmt_median(t05, len(dirs), budget)} | {fmt_median(t1, len(dirs), budget)} | "
              f"{fmt_median(c05, len(dirs), cbudget)}; {fmt_median(c1, len(dirs), cbudget)} | "
              f"{'; '.join(offline)} | {cpu} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("what", choices=["run", "report"])
    ap.add_argument("--modloco", default=str(ROOT / "build/modloco"))
    ap.add_argument("--out", required=True)
    ap.add_argument("--groups", nargs="+", default=["chain4", "chain8"])
    ap.add_argument("--methods", nargs="+", default=["spsa", "random"])
    ap.add_argument("--seeds", nargs="+", default=["1", "2", "3", "4", "5"])
    ap.add_argument("--time", default="30m")
    ap.add_argument("--procs", type=int, default=1)
    ap.add_argument("--extra", default="", help="more learn flags, e.g. '--window 5'")
    ap.add_argument("--until", type=float, default=None,
                    help="stop a run once an honest window earns this many m / 20 s (saves CPU)")
    ap.add_argument("--nice", type=int, default=10, help="niceness of the learn processes")
    args = ap.parse_args()
    if args.what == "report":
        return report(args)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    jobs = [(g, m, s) for g in args.groups for m in args.methods for s in args.seeds]
    with ThreadPoolExecutor(max_workers=args.procs) as pool:
        extra = args.extra.split()
        for d in pool.map(lambda j: run_one(args.modloco, out, *j, args.time, extra, args.until, args.nice), jobs):
            print(d, flush=True)


if __name__ == "__main__":
    main()
