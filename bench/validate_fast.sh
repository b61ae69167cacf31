#!/usr/bin/env bash
# The fast model's validation (docs/performance.md): RUNS assemblies of 25 modules x 300 s per setting and model,
# on JOBS processes, then the statistical comparison. Resumable: rerun the same command to finish what is missing.
#   bench/validate_fast.sh BUILD_DIR OUT_DIR [RUNS=50] [JOBS=2]
# environment: SETTINGS (default "S1 S2 S3 S4"), MODELS (default "reference fast"), TIME (300), MODULES (25),
#   FIRST (0): the first run index, so that a new validation takes seeds no earlier one used (reference FIRST+1 ...)
#   FAST_SET: space-separated key=value settings given to the fast runs only (--set), e.g. "world.fast_step=0.002"
set -euo pipefail
build=${1:?usage: bench/validate_fast.sh BUILD_DIR OUT_DIR [RUNS] [JOBS]}
out=${2:?usage: bench/validate_fast.sh BUILD_DIR OUT_DIR [RUNS] [JOBS]}
runs=${3:-50}
jobs=${4:-2}
settings=${SETTINGS:-S1 S2 S3 S4}
models=${MODELS:-reference fast}
bin="$build/bench/modloco_validate_fast"
mkdir -p "$out"
worker() {
  local w=$1
  for ((k = ${FIRST:-0}; k < ${FIRST:-0} + runs; ++k)); do
    ((k % jobs == w)) || continue
    for s in $settings; do
      for m in $models; do
        extra=()
        if [[ $m == fast ]]; then for kv in ${FAST_SET:-}; do extra+=(--set "$kv"); done; fi
        "$bin" run --model "$m" --setting "$s" --first "$k" --count 1 --time "${TIME:-300}" --modules "${MODULES:-25}" \
          "${extra[@]}" --out "$out/runs-$w.jsonl" > /dev/null
      done
    done
  done
}
for ((w = 0; w < jobs; ++w)); do worker "$w" & done
wait
"$bin" analyse "$out"/runs-*.jsonl --markdown
