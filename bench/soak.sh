#!/usr/bin/env bash
# Soak (docs/hardening.md, "Soak"): long runs with their memory sampled, checking that memory stays flat and
# that nothing explodes.
#
#   bench/soak.sh [--cli build/modloco] [--work /tmp/modloco-soak] [--models fast,reference|""] [--time 3600]
#                 [--budget 1h] [--interval 5] [--heaptrack SECONDS] [--skip-optimise]
#
#   1. assembly: 25 modules for --time simulated seconds (seed 1), once per model in --models
#   2. optimisation: `modloco optimise` of the shipped 4-module chain with annealing for --budget of simulated
#      time, 2 worker processes (the default evaluation: 1 s settle, 2 s blend, 20 s measured)
#   3. with --heaptrack S (Debian's heaptrack): a fast-model assembly of S simulated seconds under heaptrack, for
#      the heap's own account (peak, leaked)
# Memory: every --interval seconds the resident set (VmRSS in /proc/PID/status) of the command and of its worker
# processes, summed, into <work>/<run>.rss.csv; CPU time (user + sys, children included) and the largest
# resident set from /usr/bin/time -v. "Flat" means the largest RSS over the second half of the run is at most
# 5 % (and at least 4 MB) above the median RSS over its first fifth (after the first sample, so start-up is
# left out). Exit code 0 when every run finished without an explosion and with flat memory; 1 otherwise.
set -uo pipefail

cli=build/modloco
work=/tmp/modloco-soak
models=fast,reference
sim_time=3600
budget=1h
interval=5
heap_time=0
optimise=1
while [ $# -gt 0 ]; do
  case "$1" in
    --cli) cli=$2; shift 2 ;;
    --work) work=$2; shift 2 ;;
    --models) models=$2; shift 2 ;;
    --time) sim_time=$2; shift 2 ;;
    --budget) budget=$2; shift 2 ;;
    --interval) interval=$2; shift 2 ;;
    --heaptrack) heap_time=$2; shift 2 ;;
    --skip-optimise) optimise=0; shift ;;
    -h|--help) sed -n '2,20p' "$0"; exit 0 ;;
    *) echo "soak: unknown argument $1" >&2; exit 2 ;;
  esac
done
root=$(cd "$(dirname "$0")/.." && pwd)
cli=$(realpath "$cli")
[ -x "$cli" ] || { echo "soak: $cli is not an executable (build first)" >&2; exit 2; }
[ -x /usr/bin/time ] || { echo "soak: /usr/bin/time missing (Debian package time; ./setup installs it)" >&2; exit 2; }
mkdir -p "$work"
summary="$work/summary.txt"
: > "$summary"
failed=0

# the resident set of a process and all its descendants, in kB
tree_rss() {
  local pid=$1 total=0 p kids
  for p in $pid $(pgrep -P "$pid" 2>/dev/null); do
    kids=$(awk '/^VmRSS:/ { print $2 }' "/proc/$p/status" 2>/dev/null)
    total=$((total + ${kids:-0}))
    [ "$p" != "$pid" ] && for k in $(pgrep -P "$p" 2>/dev/null); do
      kids=$(awk '/^VmRSS:/ { print $2 }' "/proc/$k/status" 2>/dev/null)
      total=$((total + ${kids:-0}))
    done
  done
  echo "$total"
}

# run NAME CMD...: run under /usr/bin/time -v, sampling memory; prints nothing, writes NAME.* files
run_sampled() {
  local name=$1
  shift
  local t0 pid target
  t0=$(date +%s.%N)
  /usr/bin/time -v -o "$work/$name.time" "$@" > "$work/$name.out" 2> "$work/$name.err" &
  pid=$!
  echo "wall_s,rss_kB" > "$work/$name.rss.csv"
  while kill -0 "$pid" 2>/dev/null; do
    target=$(pgrep -P "$pid" | head -n 1)  # the modloco under /usr/bin/time
    if [ -n "$target" ]; then
      printf '%s,%s\n' "$(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')" \
        "$(tree_rss "$target")" >> "$work/$name.rss.csv"
    fi
    sleep "$interval"
  done
  wait "$pid"
  echo $? > "$work/$name.code"
}

# flatness of NAME.rss.csv: "median_first_fifth max_second_half growth_kB flat|GROWING samples"
flatness() {
  awk -F, 'NR > 2 { t[n] = $1; r[n] = $2; n++ }
    END {
      if (n < 5) { print "? ? ? too-few-samples " n; exit }
      m = int(n / 5); if (m < 1) m = 1
      for (i = 0; i < m; i++) {  # insertion sort (mawk has no asort)
        x = r[i]; j = i - 1
        while (j >= 0 && a[j] > x) { a[j + 1] = a[j]; j-- }
        a[j + 1] = x
      }
      med = a[int((m - 1) / 2)]
      mx = 0; for (i = int(n / 2); i < n; i++) if (r[i] > mx) mx = r[i]
      g = mx - med; lim = med * 0.05; if (lim < 4096) lim = 4096
      printf "%d %d %d %s %d\n", med, mx, g, (g <= lim ? "flat" : "GROWING"), n
    }' "$work/$1.rss.csv"
}

time_field() { grep -F "$2" "$work/$1.time" | head -n 1 | awk -F': ' '{ print $2 }'; }
cpu_s() { awk -v u="$(time_field "$1" 'User time')" -v s="$(time_field "$1" 'System time')" 'BEGIN { printf "%.1f", u + s }'; }

report() {  # NAME WHAT OK-WORDS
  local name=$1 what=$2 verdict=$3 f
  f=($(flatness "$name"))
  {
    echo "$what"
    echo "  exit code $(cat "$work/$name.code"); CPU $(cpu_s "$name") s (user + sys); wall $(time_field "$name" 'Elapsed (wall clock)')"
    echo "  max RSS $(time_field "$name" 'Maximum resident set size') kB (/usr/bin/time, largest single process)"
    echo "  sampled RSS (process + workers): median of the first fifth ${f[0]} kB, max of the second half ${f[1]} kB," \
         "growth ${f[2]} kB over ${f[4]} samples -> ${f[3]}"
    echo "  $verdict"
  } | tee -a "$summary"
  [ "${f[3]}" = flat ] || failed=1
}

json_field() {  # FILE KEY: a top-level scalar of a JSON file (one key per line, as modloco writes): of the lines
  # with that key, the least indented (a nested object may hold the same key first, e.g. found_at.sim_seconds)
  grep "^ *\"$2\":" "$1" | awk '{ match($0, /^ */); if (NR == 1 || RLENGTH < n) { n = RLENGTH; line = $0 } }
                               END { print line }' | sed -E 's/^ *"[^"]*": *//; s/,$//'
}

model_list=()
[ -n "$models" ] && IFS=, read -ra model_list <<< "$models"
for model in "${model_list[@]}"; do
  name="assemble-$model"
  rm -rf "$work/$name"
  echo "soak: $name: 25 modules x $sim_time s ..." >&2
  run_sampled "$name" "$cli" assemble --modules 25 --time "$sim_time" --seed 1 --set "world.model=$model" \
    --no-plot --out "$work/$name"
  m="$work/$name/metrics.json"
  if [ -f "$m" ]; then
    exploded=$(json_field "$m" exploded)
    verdict="simulated $(json_field "$m" sim_time) s in $(json_field "$m" steps) steps; exploded: $exploded $(json_field "$m" explosion);"
    verdict+=" docks $(json_field "$m" docks), components $(json_field "$m" components), largest group $(json_field "$m" largest_group)"
    [ "$exploded" = false ] || failed=1
  else
    verdict="no metrics.json (see $work/$name.err)"
    failed=1
  fi
  [ "$(cat "$work/$name.code")" = 0 ] || failed=1
  report "$name" "assembly, world.model = $model, 25 modules x $sim_time s, seed 1" "$verdict"
done

if [ "$optimise" = 1 ]; then
  name=optimise-sa
  rm -rf "$work/$name"
  echo "soak: $name: annealing on chain4 for $budget of simulated time ..." >&2
  run_sampled "$name" "$cli" optimise --group "$root/data/groups/chain4.json" --algo sa --budget "$budget" \
    --seed 1 --jobs 2 --out "$work/$name"
  b="$work/$name/best.json"
  if [ -f "$b" ]; then
    rows=$(($(wc -l < "$work/$name/log.csv") - 1))
    verdict="status $(json_field "$b" status); $(json_field "$b" evaluations) evaluations, $(json_field "$b" sim_seconds) s simulated,"
    verdict+=" $rows log rows; best fitness $(json_field "$b" fitness) m (info: $(json_field "$b" info))"
    [ "$(json_field "$b" status)" = '"complete"' ] || failed=1
  else
    verdict="no best.json (see $work/$name.err)"
    failed=1
  fi
  [ "$(cat "$work/$name.code")" = 0 ] || failed=1
  report "$name" "optimisation, sa on data/groups/chain4.json, budget $budget, seed 1, --jobs 2" "$verdict"
fi

if [ "$heap_time" != 0 ]; then
  if command -v heaptrack >/dev/null; then
    name=heaptrack-fast
    rm -rf "$work/$name" "$work/$name".*
    echo "soak: $name: 25 modules x $heap_time s under heaptrack ..." >&2
    heaptrack -o "$work/$name" "$cli" assemble --modules 25 --time "$heap_time" --seed 1 \
      --set world.model=fast --no-plot --out "$work/$name" > "$work/$name.out" 2>&1
    file=$(ls "$work/$name".*st 2>/dev/null | head -n 1)
    {
      echo "heaptrack, world.model = fast, 25 modules x $heap_time s ($file)"
      heaptrack_print "$file" 2>/dev/null | grep -E "^(total runtime|calls to allocation|temporary memory|peak heap|peak RSS|total memory leaked)" | sed 's/^/  /'
    } | tee -a "$summary"
  else
    echo "soak: heaptrack not installed (Debian package heaptrack; ./setup installs it)" | tee -a "$summary"
  fi
fi

echo "soak: summary in $summary" >&2
[ "$failed" = 0 ]
