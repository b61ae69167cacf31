#!/usr/bin/env python3
"""Perturbations during on-line learning (issue 18 item 5, docs/learning.md): open loop against closed loop.

  bench/perturb_race.py run    --modloco build/modloco --out runs/perturb --group chain4 --seeds 1 \
                               --learn 10m --after 10m --kinds freeze:1 slope:5 rough heavy:1 --procs 2
  bench/perturb_race.py report --out runs/perturb

`run` learns each (loop, seed) once for --learn (the base run, DIR/LOOP-sSEED/base), then copies it once per
perturbation kind and resumes the copy with `--perturb KIND --perturb-at LEARN` for --after more: the learning
before the perturbation is the base run's, window for window (a perturbation that has not struck may be chosen on
resume). The closed loop is the open loop with --closed's --set options (default: cpg.feedback_pitch=3). Every
command runs under `nice -n 10`; each one's CPU time (user + sys) goes to its folder's cpu_s.

`report` reads the logs. The speed is the honest reward (m / 20 s) averaged over --span consecutive windows (6:
three SPSA iterations, 72 s with the default 10 s windows and 2 s blends), since one window is one noisy probe.
"before" is the mean of the last --span windows before the perturbation, "right after" the mean of the first
--span after it, and the time to regain 80 % is the simulated time from the perturbation to the end of the first
run of --span windows after it whose mean reaches 0.8 x before ("-" if none does within --after).
"""
import argparse
import csv
import os
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def seconds(text):
    units = {"s": 1, "m": 60, "h": 3600}
    return float(text[:-1]) * units[text[-1]] if text[-1] in units else float(text)


def learn(modloco, d, args):
    """one `modloco learn` into d, resumed if d holds a checkpoint; skipped when d/done exists"""
    if (d / "done").exists():
        return True
    cmd = ["nice", "-n", "10", modloco, "learn"] + args + ["--out", str(d)]
    if (d / "checkpoint").exists():
        cmd.append("--resume")
    with open(str(d) + ".stdout", "a") as f:
        f.write(" ".join(cmd) + "\n")
        f.flush()
        p = subprocess.Popen(cmd, stdout=f, stderr=subprocess.STDOUT)
        _, status, ru = os.wait4(p.pid, 0)
    code = os.waitstatus_to_exitcode(status)
    if d.exists():
        prev = float((d / "cpu_s").read_text()) if (d / "cpu_s").exists() else 0.0
        (d / "cpu_s").write_text(f"{prev + ru.ru_utime + ru.ru_stime:.1f}\n")
    if code != 0:
        sys.stderr.write(f"{d}: exit {code} (see {d}.stdout)\n")
        return False
    (d / "done").write_text("")
    return True


def run_chain(a, loop, seed):
    """the base run of one (loop, seed), then its perturbed branches one after the other"""
    top = Path(a.out) / f"{loop}-s{seed}"
    top.mkdir(parents=True, exist_ok=True)
    common = ["--group", str(ROOT / "data/groups" / f"{a.group}.json"), "--method", a.method, "--seed", str(seed)]
    if loop == "closed":
        for kv in a.closed:
            common += ["--set", kv]
    base = top / "base"
    if not learn(a.modloco, base, common + ["--time", a.learn]):
        return
    total = f"{seconds(a.learn) + seconds(a.after):g}s"
    for kind in a.kinds:
        d = top / kind.replace(":", "_")
        if not d.exists():
            shutil.copytree(base, d)
            for f in ("done", "cpu_s"):
                (d / f).unlink(missing_ok=True)
        learn(a.modloco, d, common + ["--time", total, "--perturb", kind, "--perturb-at", a.learn])


def cmd_run(a):
    jobs = [(loop, s) for s in a.seeds for loop in ("open", "closed")]
    with ThreadPoolExecutor(a.procs) as ex:
        list(ex.map(lambda j: run_chain(a, *j), jobs))


def rows_of(d):
    with open(d / "log.csv") as f:
        return list(csv.DictReader(f))


def mean(xs):
    return sum(xs) / len(xs) if xs else float("nan")


def cmd_report(a):
    out = Path(a.out)
    print("| loop | seed | perturbation | before (m / 20 s) | right after | after / before | time to 80 % (min) "
          "| CPU s |")
    print("|---|---|---|---|---|---|---|---|")
    for top in sorted(p for p in out.iterdir() if p.is_dir()):
        loop, seed = top.name.rsplit("-s", 1)
        base = top / "base"
        if not (base / "log.csv").exists():
            continue
        at = float(rows_of(base)[-1]["time_s"])  # the perturbation strikes when the base run stopped
        for d in sorted(p for p in top.iterdir() if p.is_dir() and p.name != "base"):
            rows = rows_of(d)
            reward = [float(r["reward"]) for r in rows]
            t = [float(r["time_s"]) for r in rows]
            k = sum(1 for x in t if x <= at)  # windows before the perturbation
            before = mean(reward[max(0, k - a.span):k])
            after = mean(reward[k:k + a.span])
            regain = "-"
            for i in range(k + a.span, len(reward) + 1):
                if before > 0 and mean(reward[i - a.span:i]) >= 0.8 * before:
                    regain = f"{(t[i - 1] - at) / 60:.1f}"
                    break
            ratio = after / before if before > 0 else float("nan")
            cpu = (d / "cpu_s").read_text().strip() if (d / "cpu_s").exists() else "?"
            done = "" if (d / "done").exists() else " (unfinished)"
            print(f"| {loop} | {seed} | {d.name.replace('_', ':')}{done} | {before:.3f} | {after:.3f} | {ratio:.2f} "
                  f"| {regain} | {cpu} |")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("--modloco", default=str(ROOT / "build/modloco"))
    r.add_argument("--out", required=True)
    r.add_argument("--group", default="chain4")
    r.add_argument("--method", default="spsa")
    r.add_argument("--seeds", type=int, nargs="+", default=[1])
    r.add_argument("--learn", default="10m", help="learning time before the perturbation")
    r.add_argument("--after", default="10m", help="learning time after it")
    r.add_argument("--kinds", nargs="*", default=["freeze:1", "slope:5", "rough", "heavy:1"])
    r.add_argument("--closed", nargs="+", default=["cpg.feedback_pitch=3"], help="--set options of the closed loop")
    r.add_argument("--procs", type=int, default=1)
    rep = sub.add_parser("report")
    rep.add_argument("--out", required=True)
    rep.add_argument("--span", type=int, default=6, help="windows averaged into one speed")
    a = p.parse_args()
    cmd_run(a) if a.cmd == "run" else cmd_report(a)


if __name__ == "__main__":
    main()
