#!/usr/bin/env bash
# The installed tree on its own: `cmake --install` into a fresh prefix, then, from an empty folder outside the
# checkout, commands that take the shipped presets by name (docs/install.md).
# Usage: installed_tree_test.sh CMAKE BUILD_DIR WORK_DIR
set -euo pipefail
cmake=$1
build=$2
work=$3
rm -rf "$work"
mkdir -p "$work/prefix" "$work/empty"
"$cmake" --install "$build" --prefix "$work/prefix" >"$work/install.log"
for d in groups gaits sweeps; do
  [ -d "$work/prefix/share/modloco/$d" ] || { echo "no share/modloco/$d in the install"; exit 1; }
done
cd "$work/empty"
m="$work/prefix/bin/modloco"
# about 1 s evaluations, 6 s of simulated time: a few evaluations
short=(--set locomotion.settle=0.5 --set locomotion.transition=0.25 --set locomotion.eval_time=0.25
       --set locomotion.pretest_cycles=3)
"$m" optimise --group chain4 --algo random --budget 6s --seed 2 "${short[@]}" --out o
grep -q '"group": *"'"$work/prefix/share/modloco/groups/chain4.json"'"' o/best.json ||
  { echo "best.json does not name the installed group"; exit 1; }
# the README's own form: the group found through best.json
rc=0
"$m" evaluate --params o/best.json "${short[@]}" >evaluate.txt || rc=$?
[ "$rc" -le 1 ] && grep -q '^fitness ' evaluate.txt || { cat evaluate.txt; exit 1; }
# a shipped gait by name, whose meta.group is the checkout's data/groups/chain4.json
rc=0
"$m" evaluate --params chain4-network-1m "${short[@]}" >gait.txt || rc=$?
[ "$rc" -le 1 ] && grep -q '^fitness ' gait.txt || { cat gait.txt; exit 1; }
# a shipped sweep by name: 16 runs of 6 modules for 2 s
"$m" sweep --config tiny --out s --jobs 2 --no-plot >sweep.txt 2>&1 || { cat sweep.txt; exit 1; }
grep -q '16 of 16 runs recorded' sweep.txt || { cat sweep.txt; exit 1; }
# a name that is no preset is refused with the list of those that are
rc=0
"$m" optimise --group chain5 --out bad >bad.txt 2>&1 || rc=$?
[ "$rc" -eq 2 ] && grep -q 'chain4, chain8' bad.txt && [ ! -e bad ] || { cat bad.txt; exit 1; }
echo "installed tree: ok"
