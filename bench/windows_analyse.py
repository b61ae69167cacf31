#!/usr/bin/env python3
"""Sums the paired windows of `modloco_fastbias_probe --windows` (docs/performance.md, "Paired windows").

usage: bench/windows_analyse.py [--rows OUT [--assume S:D:L:DELTA:MODULES:TIME]] FILE.jsonl ...
       (one file per run, plain or gzipped; unfinished runs are skipped)

For each alternative: its docks against the run's own over the same windows (by kind), the windows in which
it docked more / fewer (with an exact two-sided sign test), and the mean per-run difference with its standard
error and Student's t over the runs (a run's windows share one trajectory, so the run is the unit).

--rows OUT appends each run's own trajectory, a whole run of its model, to OUT as a `modloco_validate_fast run`
row, for `modloco_validate_fast analyse`: docks as counted, components = modules - docks (the dock graph is a
forest), mean group size = modules / components, connections per module = 2 docks / modules. Files written
before the probe recorded its setting in the summary need --assume (e.g. S2:0.24:0.2:4:25:300).
"""
import gzip
import json
import math
import os
import sys


def sign_test(more, fewer):
    n = more + fewer
    if n == 0:
        return 1.0
    k = min(more, fewer)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2 ** n
    return min(1.0, 2 * tail)


def write_rows(runs, out, assume):
    with open(out, "a") as f:
        for p, _, s in runs:
            if "setting" in s:
                setting, d, l, delta = s["setting"], s["d_max_cm"], s["l_max_cm"], s["delta_max_deg"]
                modules, time = s["modules"], s["time"]
            elif assume:
                setting, d, l, delta, modules, time = assume
            else:
                sys.exit(f"{p}: no setting in its summary; give --assume")
            docks = sum(s["ref"]["docks"].values())
            components = modules - docks
            row = {"model": s["model"], "setting": setting, "seed": s["seed"], "modules": modules, "time": time,
                   "sets": s.get("sets", []), "d_max_cm": d, "l_max_cm": l, "delta_max_deg": delta,
                   "docks": docks, "components": components, "mean_group_size": modules / components,
                   "connections_per_module": 2 * docks / modules, "cpu_s": s["ref"]["cpu_s"],
                   "exploded": s["exploded"], "source": "modloco_fastbias_probe --windows, " + os.path.basename(p)}
            f.write(json.dumps(row, sort_keys=True) + "\n")


def main(paths, rows=None, assume=None):
    runs = []
    for p in paths:
        with (gzip.open(p, "rt") if p.endswith(".gz") else open(p)) as f:
            lines = [json.loads(line) for line in f if line.strip()]
        if not lines or not lines[-1].get("summary"):
            print(f"{p}: no summary line (unfinished), skipped", file=sys.stderr)
            continue
        runs.append((p, lines[:-1], lines[-1]))
    if not runs:
        sys.exit("no finished run")
    names = sorted({n for _, _, s in runs for n in s["alts"]})
    ref_cpu = sum(s["ref"]["cpu_s"] for _, _, s in runs) / len(runs)
    print(f"{len(runs)} runs, {sum(len(w) for _, w, _ in runs)} windows of {runs[0][2]['window']} s; "
          f"model {runs[0][2]['model']}, {ref_cpu:.1f} CPU s a run")
    for name in names:
        have = [s for _, _, s in runs if name in s["alts"]]
        kinds = {}
        diffs = []
        more = fewer = differ = 0
        cpu = 0.0
        for s in have:
            a = s["alts"][name]
            cpu += a["cpu_s"]
            more += a["windows_more"]
            fewer += a["windows_fewer"]
            differ += a["windows_differing"]
            for k in set(a["docks"]) | set(s["ref"]["docks"]):
                r0, a0 = kinds.get(k, (0, 0))
                kinds[k] = (r0 + s["ref"]["docks"].get(k, 0), a0 + a["docks"].get(k, 0))
            diffs.append(sum(a["docks"].values()) - sum(s["ref"]["docks"].values()))
        n = len(diffs)
        mean = sum(diffs) / n
        sd = math.sqrt(sum((d - mean) ** 2 for d in diffs) / (n - 1)) if n > 1 else float("nan")
        se = sd / math.sqrt(n) if n > 1 else float("nan")
        t = mean / se if n > 1 and se > 0 else float("nan")
        ref_sum = sum(r for r, _ in kinds.values())
        alt_sum = sum(a for _, a in kinds.values())
        spec = have[0].get("alt_specs", {}).get(name, name)
        print(f"\n{name} ({spec}), {n} runs, {cpu / n:.1f} CPU s a run")
        print(f"  docks: run {ref_sum}, {name} {alt_sum} ({(alt_sum - ref_sum) / max(ref_sum, 1) * 100:+.1f} %)")
        for k in sorted(kinds):
            print(f"    {k}: {kinds[k][0]} / {kinds[k][1]}")
        print(f"  windows with more / fewer docks: {more} / {fewer}, sign test p {sign_test(more, fewer):.3g}; "
              f"windows whose dock times differ: {differ}")
        print(f"  per run: {mean:+.2f} docks, sd {sd:.2f}, se {se:.2f}, t {t:+.2f} (df {n - 1})")
    if rows:
        write_rows(runs, rows, assume)


if __name__ == "__main__":
    args = sys.argv[1:]
    rows = assume = None
    while args and args[0].startswith("--"):
        if args[0] == "--rows" and len(args) > 1:
            rows, args = args[1], args[2:]
        elif args[0] == "--assume" and len(args) > 1:
            a = args[1].split(":")
            if len(a) != 6:
                sys.exit(__doc__)
            assume = (a[0], float(a[1]), float(a[2]), float(a[3]), int(a[4]), float(a[5]))
            args = args[2:]
        else:
            sys.exit(__doc__)
    if not args:
        sys.exit(__doc__)
    main(args, rows, assume)
