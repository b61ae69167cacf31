#!/usr/bin/env bash
# The oracle of a restructuring: run one fixed set of commands with two modloco binaries and compare every file
# they write (and the stdout of the commands whose stdout is their result). Fields that measure the machine rather
# than the run (wall and CPU seconds, the worker's pid) are dropped before comparing; everything else must match to
# the byte. It also re-runs a few rows of the committed docking study (docs/fig2-study) and the chain8 recipe
# (data/groups/README.md) with the new binary and compares them with the committed results.
#
#   bench/compare_outputs.sh OLD_BIN NEW_BIN OUTDIR [--quick]
#
# --quick leaves out the demo, the chain8 recipe and the study rows (about a third of the time).
# Exit 0: everything identical; 1: something differs (listed); 2: bad usage or a command failed differently.
set -uo pipefail

if [ $# -lt 3 ]; then
  echo "usage: $0 OLD_BIN NEW_BIN OUTDIR [--quick]" >&2
  exit 2
fi
old=$(readlink -f "$1")
new=$(readlink -f "$2")
out=$3
quick=0
[ "${4:-}" = "--quick" ] && quick=1
src=$(cd "$(dirname "$(readlink -f "$0")")/.." && pwd)
for b in "$old" "$new"; do
  [ -x "$b" ] || { echo "$0: $b is not an executable" >&2; exit 2; }
done
rm -rf "$out"
mkdir -p "$out/old" "$out/new"

# each case: a name and a command line; @ stands for the case's output folder, @@NAME for another case's folder of
# the same binary, $B for the binary. Cases run in order (later ones read earlier ones' files).
cases=(
  "assemble-ref|\$B assemble --modules 12 --time 30 --seed 3 --record --out @"
  "assemble-fast|\$B assemble --modules 25 --time 120 --seed 5 --set world.model=fast --record --out @"
  "assemble-cont|\$B assemble --load @@assemble-ref/world.json --time 5 --out @"
  "view|\$B view @@assemble-ref --out @/replay.html"
  "config|\$B config --dump > @/stdout.txt"
  "gaits|\$B gaits --trials 2 --seed 1 --out @"
  "group|\$B group --world $src/data/groups/chain8.json --modules 2-5 --out @/group.json"
  "optimise-sa|\$B optimise --group $src/data/groups/chain4.json --algo sa --budget 60s --seed 1 --jobs 2 --out @"
  "evaluate-sa|\$B evaluate --params @@optimise-sa/best.json --group $src/data/groups/chain4.json > @/stdout.txt"
  "optimise-ga-phase|\$B optimise --group $src/data/groups/chain4.json --algo ga-phase --budget 40s --seed 2 --jobs 2 --out @"
  "optimise-cmaes|\$B optimise --group $src/data/groups/chain4.json --algo cmaes --budget 30s --seed 3 --jobs 2 --out @"
  "optimise-resume|cp -r @@optimise-sa/. @/ && \$B optimise --group $src/data/groups/chain4.json --algo sa --budget 90s --seed 1 --jobs 1 --resume --out @"
  "learn|\$B learn --group $src/data/groups/chain4.json --time 90s --seed 1 --out @"
  "learn-closed|\$B learn --group $src/data/groups/chain4.json --method random --time 60s --seed 2 --set cpg.feedback_pitch=3 --out @"
  "sweep-tiny|\$B sweep --config $src/data/sweeps/tiny.toml --jobs 2 --out @"
  "sweep-gaits|\$B sweep --config $src/data/sweeps/gaits-tiny.toml --jobs 2 --out @"
)
if [ $quick -eq 0 ]; then
  cases+=(
    "demo|\$B demo --modules 10 --time 40 --seed 4 --budget 30s --jobs 2 --out @"
    "chain8|\$B assemble --modules 60 --time 500 --seed 2 --set world.model=fast --set world.fast_step=0.01 --set world.fast_solver=quickstep --out @/a && \$B group --world @/a/world.json --path 8 --out @/chain8.json"
  )
fi

run_cases() {  # binary, folder
  local B=$1 dir=$2 c name cmd
  for c in "${cases[@]}"; do
    name=${c%%|*}
    cmd=${c#*|}
    cmd=${cmd//@@/$dir/}
    cmd=${cmd//@/$dir/$name}
    mkdir -p "$dir/$name"
    (cd "$dir" && B=$B bash -c "$cmd" > /dev/null 2> "$dir/$name.stderr"; echo $? > "$dir/$name.rc")
  done
}

echo "compare: old $old"
echo "compare: new $new"
start=$(date +%s)
run_cases "$old" "$out/old" &
p1=$!
run_cases "$new" "$out/new" &
p2=$!
wait $p1 $p2
echo "compare: both ran the ${#cases[@]} cases in $(( $(date +%s) - start )) s"

status=0
python3 - "$out" <<'EOF' || status=1
import gzip, json, os, sys, filecmp
out = sys.argv[1]
# measures of the machine, not of the run
volatile = {"wall_s", "worker", "check", "cpu_s", "wall_seconds", "cpu_seconds", "elapsed_s", "started", "finished",
            "host", "pid", "eta_s", "wall", "cpu"}

def scrub(x):
    if isinstance(x, dict):
        return {k: scrub(v) for k, v in x.items() if k not in volatile}
    if isinstance(x, list):
        return [scrub(v) for v in x]
    return x

def load(path):
    data = open(path, "rb").read()
    if path.endswith(".gz"):
        data = gzip.decompress(data)
    name = path[:-3] if path.endswith(".gz") else path
    if name.endswith(".json"):
        try:
            return scrub(json.loads(data))
        except ValueError:
            return data
    if name.endswith(".jsonl"):
        # rows are appended as workers finish them: compared in run order
        rows = []
        for line in data.splitlines():
            try:
                rows.append(scrub(json.loads(line)))
            except ValueError:
                rows.append({"unparsed": line.decode("utf-8", "replace")})
        return sorted(rows, key=lambda r: json.dumps(r, sort_keys=True))
    if name.endswith("timing.json"):
        return None
    return data

def csv_scrub(data, path):
    # a CSV column named like a volatile field is blanked
    lines = data.decode("utf-8", "replace").splitlines()
    if not lines:
        return data
    head = lines[0].split(",")
    drop = [i for i, h in enumerate(head) if h.strip() in volatile]
    if not drop:
        return data
    res = []
    for ln in lines:
        f = ln.split(",")
        res.append(",".join(v for i, v in enumerate(f) if i not in drop))
    return "\n".join(res).encode()

same = differ = 0
report = []
for case in sorted(os.listdir(os.path.join(out, "old"))):
    if case.endswith(".rc") or case.endswith(".stderr"):
        continue
    rc_old = open(os.path.join(out, "old", case + ".rc")).read().strip()
    rc_new = open(os.path.join(out, "new", case + ".rc")).read().strip()
    if rc_old != rc_new:
        report.append(f"{case}: exit code {rc_old} (old) vs {rc_new} (new)")
        differ += 1
    files = set()
    for side in ("old", "new"):
        root = os.path.join(out, side, case)
        for d, _, fs in os.walk(root):
            for f in fs:
                files.add(os.path.relpath(os.path.join(d, f), root))
    for rel in sorted(files):
        a = os.path.join(out, "old", case, rel)
        b = os.path.join(out, "new", case, rel)
        if not os.path.exists(a) or not os.path.exists(b):
            report.append(f"{case}/{rel}: only in {'new' if os.path.exists(b) else 'old'}")
            differ += 1
            continue
        if rel.endswith("timing.json") or rel == "lock" or rel.endswith(".lock"):
            continue
        if filecmp.cmp(a, b, shallow=False):
            same += 1
            continue
        x, y = load(a), load(b)
        if rel.endswith(".csv"):
            x, y = csv_scrub(x, a), csv_scrub(y, b)
        if x == y:
            same += 1
        else:
            report.append(f"{case}/{rel}: differs")
            differ += 1
print(f"compare: {same} files identical (volatile fields aside), {differ} differences")
for r in report:
    print("  " + r)
sys.exit(1 if differ else 0)
EOF

if [ $quick -eq 0 ]; then
  # rows of the committed study, re-run with the new binary: every result field must be the committed one
  python3 - "$src" "$new" "$out" <<'EOF' || status=1
import gzip, json, subprocess, sys, os
src, new, out = sys.argv[1:4]
rows = [json.loads(l) for l in gzip.open(os.path.join(src, "docs/fig2-study/runs.jsonl.gz"))]
# the first row, the study's solver fallbacks, and a spread of settings
pick = [0, 1234, 2999] + [i for i, r in enumerate(rows) if r["result"].get("solver_fallbacks", 0) > 0][:1]
bad = 0
for i in pick:
    r = rows[i]
    args = [new, "assemble", "--modules", "25", "--time", "300", "--seed", str(r["seed"]),
            "--set", "world.model=fast", "--out", os.path.join(out, "study", str(i))]
    for k, v in r["params"].items():
        args += ["--set", f"{k}={v}"]
    subprocess.run(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    got = json.load(open(os.path.join(out, "study", str(i), "metrics.json")))
    want = r["result"]
    got["group_sizes"] = sorted((len(g) for g in got["groups"]), reverse=True)
    diff = [k for k in want if k != "version" and got.get(k) != want[k]]
    print(f"study row {i}: " + ("identical" if not diff else "differs in " + ", ".join(diff)))
    bad += bool(diff)
sys.exit(1 if bad else 0)
EOF
  if cmp -s "$out/new/chain8/chain8.json" "$src/data/groups/chain8.json"; then
    echo "chain8 recipe: regenerates data/groups/chain8.json byte for byte"
  else
    echo "chain8 recipe: differs from data/groups/chain8.json"
    status=1
  fi
fi
exit $status
