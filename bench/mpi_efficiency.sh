#!/bin/bash
# MPI efficiency (wall time at 1 and 2 ranks) of a sweep and of an optimisation, and byte-identity of both at
# 4 ranks oversubscribed (docs/benchmarks.md). Usage: bench/mpi_efficiency.sh BUILD_DIR OUT_DIR
# As root, OpenMPI needs --allow-run-as-root; --oversubscribe allows more ranks than cores.
set -u
B=$(realpath "$1")/modloco
OUT=$2
SRC=$(cd "$(dirname "$0")/.." && pwd)
M="mpirun --allow-run-as-root --oversubscribe"
OPT="optimise --group $SRC/data/groups/chain4.json --algo random --option batch=4 --seed 3 --budget 120s"
mkdir -p "$OUT" && cd "$OUT" && rm -rf eff-*
t() {
  echo "== $1  start $(date -u +%H:%M:%S) load $(cut -d' ' -f1-3 /proc/loadavg)"; shift
  /usr/bin/time -f "wall %e user %U sys %S" nice -n 10 "$@" 2>&1 | grep -E "wall|best|recorded \("
  echo "   end load $(cut -d' ' -f1-3 /proc/loadavg)"
}
t "sweep np1" $M -np 1 "$B" sweep --config "$SRC/bench/mpi_eff.toml" --out eff-s1 --no-plot
t "sweep np2" $M -np 2 "$B" sweep --config "$SRC/bench/mpi_eff.toml" --out eff-s2 --no-plot
t "opt np1" $M -np 1 "$B" $OPT --out eff-o1
t "opt np2" $M -np 2 "$B" $OPT --out eff-o2
t "opt np4" $M -np 4 "$B" $OPT --out eff-o4
t "sweep np4" $M -np 4 "$B" sweep --config "$SRC/bench/mpi_eff.toml" --out eff-s4 --no-plot
for k in s2 s4; do cmp eff-s1/aggregate.csv eff-$k/aggregate.csv && echo "sweep $k: aggregate.csv identical to 1 rank"; done
for k in o2 o4; do cmp eff-o1/best.json eff-$k/best.json && cmp eff-o1/log.csv eff-$k/log.csv &&
  echo "optimise $k: best.json and log.csv identical to 1 rank"; done
