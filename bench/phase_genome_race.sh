#!/bin/bash
# Issue 19's measurement: `ga-phase` with the consistent phase genomes (locomotion.phase_genome per_oscillator and
# tree), each with the seed's adaptive rule and with the phase rule (cpg.adapt_rule = phase, with the amplitude
# regulation at 1/s it is designed for), in the simulated budget of the docs/locomotion.md race. Every run is a
# bench/locomotion_race.sh run (same options, resumable, CPU per run in DIR/*.cpu), tagged GENOME-RULE; `report`
# prints the race's table for all of them. Not a test: about 1-3 CPU minutes per 30-minute chain4 run.
#
# usage: bench/phase_genome_race.sh run    [--modloco BIN] [--out DIR] [--budget 30m] [--seeds "1 2 3"]
#                                          [--group FILE] [--procs 2] [--genomes "per_oscillator tree"]
#                                          [--rules "seed phase"] [--option K=V ...]
#        bench/phase_genome_race.sh report [--modloco BIN] [--out DIR] [--horizon 30m]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
mode=${1:-}; shift || true
modloco=$here/build/modloco out=runs/phase_genome_race budget=30m seeds="1 2 3" group=$here/data/groups/chain4.json
procs=2 genomes="per_oscillator tree" rules="seed phase" horizon=30m options=()
while [ $# -gt 0 ]; do
  case $1 in
    --modloco) modloco=$2 ;; --out) out=$2 ;; --budget) budget=$2 ;; --seeds) seeds=$2 ;; --group) group=$2 ;;
    --procs) procs=$2 ;; --genomes) genomes=$2 ;; --rules) rules=$2 ;; --horizon) horizon=$2 ;;
    --option) options+=(--option "$2") ;;
    *) echo "phase_genome_race.sh: unknown argument '$1' (see the usage lines at the top)" >&2; exit 2 ;;
  esac
  shift 2
done
race=$here/bench/locomotion_race.sh
case $mode in
  run)
    for g in $genomes; do
      for r in $rules; do
        control=()
        [ "$r" = phase ] && control=(--set cpg.amplitude_control=1)
        "$race" run --modloco "$modloco" --out "$out" --budget "$budget" --seeds "$seeds" --procs "$procs" \
          --group "$group" --algos ga-phase --tag "$g-$r" --set "locomotion.phase_genome=$g" \
          --set "cpg.adapt_rule=$r" "${control[@]}" "${options[@]}"
      done
    done
    ;;
  report) "$race" report --modloco "$modloco" --out "$out" --horizon "$horizon" ;;
  *) sed -n 8,11p "$0" >&2; exit 2 ;;
esac
