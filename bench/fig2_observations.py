#!/usr/bin/env python3
"""The seed's three observations of its docking study (section 2.2.2, Figs 2.1/2.2), checked on a sweep's runs.

    bench/fig2_observations.py runs/fig2/runs.jsonl [--markdown]
    bench/fig2_observations.py docs/fig2-study/runs.jsonl.gz      (gzipped rows are read as they are)

Reads one JSON line per run (`modloco sweep` of data/sweeps/docking-fig2*.toml, docs/sweeps.md) and tests, on the
number of connected components at the end of each run. The other two metrics are functions of it while every group
is a tree (components = modules - docks, mean group size = modules / components, connections per module =
2 docks / modules); the script counts the runs where that does not hold (a group with a cycle) and says so.

1. "d_max plays no influence": for every (l_max, delta_max), the difference of mean components between the two
   d_max values (Welch's t, Holm over all pairs), and their inverse-variance pooled difference;
2. "small l_max create more groups": for every (d_max, delta_max), the least-squares slope of components against
   l_max (per cm), how many slopes are negative, and their mean;
3. "components decrease as delta_max increases": for every (d_max, l_max), the slope against delta_max (per
   degree), how many are negative, and their mean.

Runs flagged exploded are left out, as the sweep's aggregate.csv leaves them out, and counted. Settings with
fewer than two finished runs are left out and counted. Uses only the standard library.
"""
import argparse
import collections
import gzip
import json
import math
import statistics
import sys


def welch(a, b):
    """difference of means b - a, its standard error and a two-sided p (normal approximation of Welch's t:
    adequate at the study's 50 runs a setting, marked as such in the output)."""
    ma, mb = statistics.fmean(a), statistics.fmean(b)
    se = math.sqrt(statistics.variance(a) / len(a) + statistics.variance(b) / len(b))
    if se == 0:
        return mb - ma, 0.0, 1.0 if mb == ma else 0.0
    z = (mb - ma) / se
    return mb - ma, se, math.erfc(abs(z) / math.sqrt(2))


def holm(ps):
    order = sorted(range(len(ps)), key=lambda i: ps[i])
    out, running = [0.0] * len(ps), 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (len(ps) - rank) * ps[i]))
        out[i] = running
    return out


def slope(xs, ys):
    """least-squares slope of ys on xs and its standard error (nan when it cannot be had)"""
    mx, my = statistics.fmean(xs), statistics.fmean(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    if sxx <= 0:
        return float("nan"), float("nan")
    b = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
    if len(xs) < 3:
        return b, float("nan")
    rss = sum((y - my - b * (x - mx)) ** 2 for x, y in zip(xs, ys))
    return b, math.sqrt(rss / (len(xs) - 2) / sxx)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", help="runs.jsonl (or runs.jsonl.gz) of a docking-fig2 sweep")
    ap.add_argument("--markdown", action="store_true", help="tables in Markdown")
    args = ap.parse_args()

    comps = collections.defaultdict(list)  # (d, l, delta) -> components of each run
    bad = 0
    cyclic = 0  # runs whose groups are not all trees
    exploded = 0  # left out, as the sweep's aggregate leaves them out
    opener = gzip.open if args.runs.endswith(".gz") else open
    with opener(args.runs, "rt", encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line:
                continue
            try:
                row = json.loads(line)
                p = row["params"]
                key = (float(p["dock.d_max_cm"]), float(p["dock.l_max_cm"]), float(p["dock.delta_max_deg"]))
                r = row["result"]
                if r.get("exploded"):
                    exploded += 1
                    continue
                comps[key].append(r["components"])
                if "group_sizes" in r and r["components"] != sum(r["group_sizes"]) - r["docks"]:
                    cyclic += 1
            except (ValueError, KeyError, TypeError) as e:
                bad += 1
                print(f"{args.runs}:{n}: skipped ({e})", file=sys.stderr)
    short = [k for k, v in comps.items() if len(v) < 2]
    for k in short:
        del comps[k]
    if not comps:
        sys.exit(f"{args.runs}: no setting with two or more runs")
    ds = sorted({k[0] for k in comps})
    ls = sorted({k[1] for k in comps})
    deltas = sorted({k[2] for k in comps})
    runs = sum(len(v) for v in comps.values())
    print(f"{runs} runs in {len(comps)} settings (d_max {ds} cm, l_max {ls} cm, delta_max {deltas} deg); "
          f"{len(short)} settings with fewer than 2 runs left out; {bad} unreadable lines; "
          f"{exploded} exploded runs left out; "
          f"{cyclic} runs with a group that is not a tree (where the other two metrics do not follow components)")
    sep = " | " if args.markdown else "  "

    def table(header, rows):
        if args.markdown:
            print("| " + " | ".join(header) + " |")
            print("|" + "---|" * len(header))
            for r in rows:
                print("| " + " | ".join(r) + " |")
        else:
            print(sep.join(header))
            for r in rows:
                print(sep.join(r))

    # 1. d_max
    print("\n1. d_max: components at the larger d_max minus at the smaller, per (l_max, delta_max)")
    if len(ds) == 2:
        pairs = [(l, dl) for l in ls for dl in deltas if (ds[0], l, dl) in comps and (ds[1], l, dl) in comps]
        res = [welch(comps[(ds[0], l, dl)], comps[(ds[1], l, dl)]) for l, dl in pairs]
        adj = holm([r[2] for r in res]) if res else []
        table(["l_max cm", "delta_max deg", "difference", "se", "p (normal)", "p (Holm)"],
              [[f"{l:g}", f"{dl:g}", f"{d:+.2f}", f"{se:.2f}", f"{p:.3f}", f"{a:.3f}"]
               for (l, dl), (d, se, p), a in zip(pairs, res, adj)])
        w = [1 / se ** 2 for _, se, _ in res if se > 0]
        if w:
            pooled = sum(d / se ** 2 for d, se, _ in res if se > 0) / sum(w)
            pse = math.sqrt(1 / sum(w))
            print(f"pooled difference {pooled:+.3f} ± {pse:.3f} components "
                  f"(95 % interval {pooled - 1.96 * pse:+.2f} to {pooled + 1.96 * pse:+.2f}); "
                  f"{sum(a < 0.05 for a in adj)} of {len(adj)} pairs differ after Holm")
    else:
        print("needs exactly two d_max values")

    # 2. and 3. slopes
    def slopes(title, unit, fixed_a, fixed_b, axis, keyf):
        print(f"\n{title}")
        rows, values = [], []
        for a in fixed_a:
            for b in fixed_b:
                xs, ys = [], []
                for x in axis:
                    k = keyf(a, b, x)
                    if k in comps:
                        xs += [x] * len(comps[k])
                        ys += comps[k]
                if len(set(xs)) >= 2:
                    s, se = slope(xs, ys)
                    values.append((s, se))
                    rows.append([f"{a:g}", f"{b:g}", f"{s:+.3f}", f"{se:.3f}", str(len(set(xs)))])
        return rows, values

    def summary(values, unit):
        if not values:
            return
        neg = sum(s < 0 for s, _ in values)
        sig = sum(s + 1.96 * se < 0 for s, se in values if se == se)
        print(f"{neg} of {len(values)} slopes negative, {sig} of them with the whole 95 % interval below zero; "
              f"mean {statistics.fmean(s for s, _ in values):+.4f} {unit}")

    rows, v2 = slopes("2. l_max: slope of components against l_max (per cm), per (d_max, delta_max)", "cm",
                      ds, deltas, ls, lambda d, dl, l: (d, l, dl))
    table(["d_max cm", "delta_max deg", "slope per cm", "se", "l_max values"], rows)
    summary(v2, "a cm")
    rows, v3 = slopes("3. delta_max: slope of components against delta_max (per degree), per (d_max, l_max)", "deg",
                      ds, ls, deltas, lambda d, l, dl: (d, l, dl))
    table(["d_max cm", "l_max cm", "slope per degree", "se", "delta_max values"], rows)
    summary(v3, "a degree")


if __name__ == "__main__":
    main()
