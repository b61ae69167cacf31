#!/usr/bin/env bash
# Kill-anywhere trials (docs/hardening.md, "Kill trials"): `modloco sweep` and `modloco optimise` are killed
# at random moments (SIGKILL by default), rerun into the same folder until they finish, and their results are
# compared byte for byte with an uninterrupted run of the same command.
#
#   bench/kill_trials.sh [--cli build/modloco] [--trials 20] [--seed 1] [--signal KILL|INT|TERM]
#                        [--work /tmp/modloco-kill-trials] [--only sweep|optimise] [--budget 90s] [--keep]
#
# Each trial starts from an empty folder and is killed 1-4 times (each kill lands at a uniform moment of the
# time the uninterrupted run takes; a kill that comes after the command finished does not count and the
# trial goes on). What is compared:
#   sweep:    aggregate.csv, every fig_* file, and runs.jsonl as a set of lines without the fields that say
#             where and how fast a run ran (wall_s, worker) and the line check that covers them
#   optimise: log.csv and best.json, byte for byte
# Exit code 0 when every trial matched; 1 otherwise (the failing folders are kept and named).
set -uo pipefail

cli=build/modloco
trials=20
seed=1
sig=KILL
work=/tmp/modloco-kill-trials
only=
budget_arg=90s
keep=0
while [ $# -gt 0 ]; do
  case "$1" in
    --cli) cli=$2; shift 2 ;;
    --trials) trials=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --signal) sig=$2; shift 2 ;;
    --work) work=$2; shift 2 ;;
    --only) only=$2; shift 2 ;;
    --budget) budget_arg=$2; shift 2 ;;
    --keep) keep=1; shift ;;
    -h|--help) sed -n '2,16p' "$0"; exit 0 ;;
    *) echo "kill_trials: unknown argument $1" >&2; exit 2 ;;
  esac
done
root=$(cd "$(dirname "$0")/.." && pwd)
cli=$(realpath "$cli")
[ -x "$cli" ] || { echo "kill_trials: $cli is not an executable (build first)" >&2; exit 2; }
rm -rf "$work" && mkdir -p "$work"

# a reproducible stream of uniform numbers in [0, 1): awk's generator, reseeded from the last draw; `draw` sets U
# (not a $(...) subshell, which would lose the state)
rng_state=$seed
draw() {
  local out
  out=$(awk -v s="$rng_state" 'BEGIN { srand(s); printf "%.6f %d\n", rand(), int(rand() * 2147483647) }')
  rng_state=${out#* }
  U=${out% *}
}

now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.3f", b - a }'; }

# a sweep's results without the fields that depend on scheduling
normalise_runs() {
  sed -E 's/,"wall_s":[^,]*,"worker":"[^"]*"//; s/,"check":"[0-9a-f]*"//' "$1" | sort
}

same_sweep() {  # reference folder, trial folder
  local a=$1 b=$2 f
  cmp -s "$a/aggregate.csv" "$b/aggregate.csv" || { echo "aggregate.csv differs"; return 1; }
  cmp -s <(normalise_runs "$a/runs.jsonl") <(normalise_runs "$b/runs.jsonl") || { echo "runs.jsonl differs"; return 1; }
  for f in "$a"/fig_*; do
    cmp -s "$f" "$b/$(basename "$f")" || { echo "$(basename "$f") differs"; return 1; }
  done
  [ "$(cd "$a" && ls fig_* 2>/dev/null)" = "$(cd "$b" && ls fig_* 2>/dev/null)" ] || { echo "figure files differ"; return 1; }
}

same_optimise() {
  local a=$1 b=$2 f
  for f in log.csv best.json; do
    cmp -s "$a/$f" "$b/$f" || { echo "$f differs"; return 1; }
  done
}

failures=0
total_kills=0
report="$work/trials.tsv"
printf 'command\ttrial\tkills\tmoments (s after each start; * = landed, f = the run had finished)\tresult\n' > "$report"

# the share of the work a folder still lacks (sweep: runs not recorded; optimise: budget not spent)
left_share() {
  local kind=$1 dir=$2
  if [ "$kind" = sweep ]; then
    local total done=0
    total=$(wc -l < "$work/sweep-reference/runs.jsonl")
    [ -f "$dir/runs.jsonl" ] && done=$(wc -l < "$dir/runs.jsonl")
    awk -v d="$done" -v t="$total" 'BEGIN { x = 1 - d / t; print (x < 0.1 ? 0.1 : x) }'
  else
    local spent=0
    [ -f "$dir/log.csv" ] && spent=$(tail -n 1 "$dir/log.csv" | cut -d, -f3)
    case "$spent" in ''|*[!0-9.e+-]*) spent=0 ;; esac
    awk -v s="$spent" -v b="$budget" 'BEGIN { x = 1 - s / b; print (x < 0.1 ? 0.1 : x) }'
  fi
}

# trial KIND N DIR FULL CMD...: kill CMD 1-4 times at random moments, then let it finish; compare
trial() {
  local kind=$1 n=$2 dir=$3 full=$4
  shift 4
  local kills=0 moments="" code=0 max_kills
  draw
  max_kills=$(awk -v u="$U" 'BEGIN { print 1 + int(u * 4) }')
  rm -rf "$dir" "$dir.log"
  while :; do
    local args=("$@")
    if [ "$kind" = optimise ] && [ -f "$dir/checkpoint" ]; then args+=(--resume); fi
    if [ "$kills" -ge "$max_kills" ]; then
      "${args[@]}" >>"$dir.log" 2>&1
      code=$?
      break
    fi
    local delay
    draw
    delay=$(awk -v u="$U" -v f="$full" -v l="$(left_share "$kind" "$dir")" 'BEGIN { printf "%.3f", u * f * l }')
    "${args[@]}" >>"$dir.log" 2>&1 &
    local pid=$!
    sleep "$delay"
    kill -s "$sig" "$pid" 2>/dev/null
    { wait "$pid"; } 2>/dev/null
    code=$?
    if [ "$code" -ne 0 ]; then
      kills=$((kills + 1))
      moments+="${delay}* "
    elif [ "$kills" -eq 0 ]; then
      moments+="${delay}f "  # finished before the kill: start afresh, so every trial ends killed and resumed
      rm -rf "$dir"
    else
      moments+="${delay}f "
      break
    fi
    sleep 0.2  # the workers die with their parent (PR_SET_PDEATHSIG); let them
  done
  local verdict ok
  if [ "$code" -ne 0 ]; then
    verdict="the last run exited $code"
    ok=1
  elif [ "$kind" = sweep ]; then
    verdict=$(same_sweep "$work/sweep-reference" "$dir")
    ok=$?
  else
    verdict=$(same_optimise "$work/optimise-reference-$algo" "$dir")
    ok=$?
  fi
  total_kills=$((total_kills + kills))
  local label="$kind${algo:+ $algo}"
  if [ $ok -eq 0 ]; then
    printf '%s\t%d\t%d\t%s\tidentical\n' "$label" "$n" "$kills" "$moments" >> "$report"
    [ "$keep" -eq 1 ] || rm -rf "$dir" "$dir.log"
  else
    failures=$((failures + 1))
    printf '%s\t%d\t%d\t%s\tDIFFERENT: %s (kept: %s)\n' "$label" "$n" "$kills" "$moments" "$verdict" "$dir" >> "$report"
  fi
  echo "kill_trials: $label trial $n: $kills kills ($moments) -> ${verdict:-identical}" >&2
}

timed() {  # prints the wall seconds CMD took
  local t0
  t0=$(now)
  "$@" >/dev/null 2>&1 || { echo "kill_trials: reference run failed: $*" >&2; exit 1; }
  elapsed "$t0" "$(now)"
}

if [ -z "$only" ] || [ "$only" = sweep ]; then
  algo=
  sweep_cfg="$root/data/sweeps/tiny.toml"
  sweep=("$cli" sweep --config "$sweep_cfg" --jobs 2)
  full=$(timed "${sweep[@]}" --out "$work/sweep-reference")
  echo "kill_trials: uninterrupted sweep: ${full} s wall" >&2
  for ((i = 1; i <= trials; i++)); do
    trial sweep "$i" "$work/sweep-$i" "$full" "${sweep[@]}" --out "$work/sweep-$i"
  done
fi

if [ -z "$only" ] || [ "$only" = optimise ]; then
  short=(--set locomotion.settle=0.5 --set locomotion.transition=0.5 --set locomotion.eval_time=2
         --set locomotion.pretest_cycles=3)
  declare -A algo_args=(
    [sa]="--algo sa --option per_level=4 --budget $budget_arg"
    [random]="--algo random --option batch=4 --budget $budget_arg"
    [cmaes]="--algo cmaes --budget $budget_arg"
    [ga]="--algo ga --option population=8 --option parents=3 --option children=5 --budget $budget_arg"
  )
  declare -A algo_full
  budget=${budget_arg%s}  # seconds, for the share of the work left
  for algo in sa random cmaes ga; do
    # shellcheck disable=SC2206
    extra=(${algo_args[$algo]})
    algo_full[$algo]=$(timed "$cli" optimise --group "$root/data/groups/chain4.json" "${extra[@]}" --seed 5 \
                             --jobs 2 "${short[@]}" --out "$work/optimise-reference-$algo")
    echo "kill_trials: uninterrupted optimise $algo: ${algo_full[$algo]} s wall" >&2
  done
  algos=(sa random cmaes ga)
  for ((i = 1; i <= trials; i++)); do
    algo=${algos[$(( (i - 1) % 4 ))]}
    # shellcheck disable=SC2206
    extra=(${algo_args[$algo]})
    trial optimise "$i" "$work/optimise-$i" "${algo_full[$algo]}" \
      "$cli" optimise --group "$root/data/groups/chain4.json" "${extra[@]}" --seed 5 --jobs 2 "${short[@]}" \
      --out "$work/optimise-$i"
  done
fi

echo
column -t -s $'\t' "$report"
echo
echo "kill_trials: signal $sig, seed $seed: $total_kills kills landed, $failures trial(s) differing; table in $report"
[ "$failures" -eq 0 ]
