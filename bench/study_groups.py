#!/usr/bin/env python3
"""Cut the benchmark set of tree groups (issue 18 item 4) out of assembly runs of the committed docking study.

    bench/study_groups.py MODLOCO OUTDIR [--work DIR]

For each group size 3..8 it takes two runs of docs/fig2-study/runs.jsonl.gz whose largest group has that size
(exactly one group of that size, so the choice is not a tie): the first such run in the file and the one half-way
down the list of such runs, moving on to the next run when the group is not a tree. Each run is re-assembled with
the study's own command (25 modules, 300 s, the fast model, its seed and docking parameters), then
`modloco group` takes its largest group, stood without wheels. Twelve files NAME.json and index.json (where each
came from, and its shape) go into OUTDIR. The same modloco version writes the same bytes.
"""
import argparse
import gzip
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
STUDY = os.path.join(HERE, "..", "docs", "fig2-study", "runs.jsonl.gz")


def assemble_command(modloco, row, out):
    cmd = [modloco, "assemble", "--modules", "25", "--time", "300", "--seed", str(row["seed"]),
           "--set", "world.model=fast", "--out", out]
    for k, v in sorted(row["params"].items()):
        cmd += ["--set", f"{k}={v}"]
    return cmd


def degrees(group):
    deg = [0] * len(group["modules"])
    for d in group["docks"]:
        deg[d["a"]["module"]] += 1
        deg[d["b"]["module"]] += 1
    return deg


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("modloco")
    ap.add_argument("outdir")
    ap.add_argument("--work", default="runs/study-groups", help="folder for the assembly runs")
    a = ap.parse_args()
    rows = [json.loads(line) for line in gzip.open(STUDY)]
    os.makedirs(a.outdir, exist_ok=True)
    index = []
    for size in range(3, 9):
        runs = [i for i, r in enumerate(rows)
                if r["result"]["largest_group"] == size and r["result"]["group_sizes"].count(size) == 1]
        if len(runs) < 2:
            sys.exit(f"study_groups: fewer than two runs with a largest group of {size}")
        taken = 0
        for start in (0, len(runs) // 2):
            for i in runs[start:] + runs[:start]:
                if any(e["row"] == i for e in index):
                    continue
                row = rows[i]
                work = os.path.join(a.work, f"row{i}")
                if not os.path.exists(os.path.join(work, "world.json")):
                    subprocess.run(assemble_command(a.modloco, row, work), check=True,
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                got = json.load(open(os.path.join(work, "metrics.json")))
                if got["largest_group"] != size:
                    sys.exit(f"study_groups: row {i} re-assembled to a largest group of {got['largest_group']}, "
                             f"the study says {size}: this modloco does not reproduce the study")
                name = f"s{size}-row{i}"
                out = os.path.join(a.outdir, name + ".json")
                subprocess.run([a.modloco, "group", "--world", os.path.join(work, "world.json"), "--out", out],
                               check=True, stdout=subprocess.DEVNULL)
                group = json.load(open(out))
                if len(group["docks"]) != len(group["modules"]) - 1:
                    os.remove(out)  # a cycle: the seed's wiring is for trees
                    continue
                deg = degrees(group)
                index.append({"name": name, "row": i, "modules": size, "seed": str(row["seed"]),
                              "params": row["params"], "chain": max(deg) <= 2,
                              "degrees": sorted(deg, reverse=True),
                              "commands": [" ".join(assemble_command("modloco", row, "runs/" + name)),
                                           f"modloco group --world runs/{name}/world.json --out data/groups/study/{name}.json"]})
                taken += 1
                break
        if taken != 2:
            sys.exit(f"study_groups: found {taken} tree groups of {size} modules")
    with open(os.path.join(a.outdir, "index.json"), "w") as f:
        json.dump(index, f, indent=1)
        f.write("\n")
    for e in index:
        shape = "chain" if e["chain"] else "tree, degrees " + "".join(map(str, e["degrees"]))
        print(f"{e['name']}: {e['modules']} modules, {shape}")


if __name__ == "__main__":
    main()
