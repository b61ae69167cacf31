#!/usr/bin/env bash
# Build the libFuzzer targets (clang, ASan + UBSan, MODLOCO_FUZZ=ON) and fuzz each loader for SECONDS.
#
#   fuzz/run.sh [SECONDS] [TARGET...]     default: 60 s each, every target
#   fuzz/run.sh ci [TARGET...]            CI's run: a fixed number of inputs per target from a fixed seed
#   targets: config world checkpoint trajectory sweep sweep_record
#
# A timed run explores differently every time (libFuzzer seeds itself from the clock), so it is for finding
# bugs by hand. `ci` runs libFuzzer with -seed=1 and -runs=N (N per target below, about 20-40 s each on a
# 2-core VM), starting from the committed corpora only: the same inputs every time, so CI passes or fails
# on the code, not on luck (docs/hardening.md).
#
# Environment: BUILD (default build-fuzz), JOBS (fuzzing processes per target, default 1), NICE (default 0).
# Each target reads its committed corpus (data/fuzz/<target>/seeds and regressions, never written) and keeps
# what it discovers in $BUILD/fuzz-corpus/<target>/, so a later run continues from there. A crash, a leak, a
# UB report, an input slower than 25 s or one wanting more than 2 GB is written to $BUILD/fuzz-crashes/<target>/
# and the script exits 1 after trying every target. Long runs and what to do with a crash: docs/hardening.md.
set -euo pipefail
cd "$(dirname "$0")/.."

seconds=${1:-60}
shift || true
ci=0
if [ "$seconds" = ci ]; then ci=1; fi
declare -A ci_runs=([config]=60000 [world]=100000 [checkpoint]=8000 [trajectory]=200000 [sweep]=150000
                    [sweep_record]=8000)
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(config world checkpoint trajectory sweep sweep_record)
build=${BUILD:-build-fuzz}
jobs=${JOBS:-1}
nice=${NICE:-0}

if [ ! -f "$build/CMakeCache.txt" ]; then
  CC=${CC:-clang} CXX=${CXX:-clang++} cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DMODLOCO_FUZZ=ON -DMODLOCO_BUILD_TESTS=OFF -DMODLOCO_BUILD_BENCH=OFF -DMODLOCO_BUILD_VIEWER=OFF >/dev/null
fi
cmake --build "$build" -j2 --target "${targets[@]/#/fuzz_}"

# known leaks in libraries we do not build, nothing else (fuzz/lsan.supp says which and why)
export LSAN_OPTIONS="suppressions=$PWD/fuzz/lsan.supp:print_suppressions=0${LSAN_OPTIONS:+:$LSAN_OPTIONS}"

failed=()
for t in "${targets[@]}"; do
  work="$build/fuzz-corpus/$t"
  crashes="$build/fuzz-crashes/$t"
  mkdir -p "$work" "$crashes"
  if [ "$ci" = 1 ]; then
    # a fresh working corpus, so that nothing found by an earlier run changes the inputs
    rm -rf "$work" && mkdir -p "$work"
    echo "== fuzz $t: ${ci_runs[$t]} inputs from seed 1"
    limit=(-seed=1 -runs="${ci_runs[$t]}" -max_total_time=300)
  else
    echo "== fuzz $t for ${seconds} s"
    limit=(-max_total_time="$seconds")
  fi
  args=("${limit[@]}" -timeout=25 -rss_limit_mb=2048 -print_final_stats=1
        -artifact_prefix="$crashes/" "$work" "data/fuzz/$t/seeds")
  # git keeps no empty folder, and libFuzzer stops at a corpus folder that is missing
  if [ -d "data/fuzz/$t/regressions" ]; then args+=("data/fuzz/$t/regressions"); fi
  if [ "$jobs" -gt 1 ]; then args=(-fork="$jobs" -ignore_crashes=1 "${args[@]}"); fi
  if ! nice -n "$nice" "$build/fuzz/fuzz_$t" "${args[@]}" >"$build/fuzz-$t.log" 2>&1; then
    failed+=("$t")
    tail -n 60 "$build/fuzz-$t.log"
  fi
  grep -E '^stat::(number_of_executed_units|peak_rss_mb)|^Done [0-9]+ runs|^#[0-9]+.*DONE' "$build/fuzz-$t.log" | tail -n 3 || true
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz: findings in: ${failed[*]} (inputs in $build/fuzz-crashes/)" >&2
  exit 1
fi
echo "fuzz: no findings in ${targets[*]}"
