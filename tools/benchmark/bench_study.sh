#!/usr/bin/env bash
# The study's benchmark: 1000 trials of the study's 12 methods at one pixel
# sigma (0.5 px, the study's robot noise) on CS_synthetic_3, on every core.
# Prints the wall time and where the time goes (per trial: the noisy problem
# with its PnP, then each method's solve).
#   tools/benchmark/bench_study.sh [path/to/CS_synthetic_3/dataset.yaml] [trials]
set -euo pipefail
cd "$(dirname "$0")/../.."
dataset="${1:-../shared/datasets/CS_synthetic_3/dataset.yaml}"
trials="${2:-1000}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
start=$(date +%s.%N)
build/bin/study --dataset "$dataset" --methods study --trials "$trials" --pixel-sigma 0.5 \
  --robot-noise study --json "$out/run.json" >"$out/table.txt" 2>"$out/err.txt"
end=$(date +%s.%N)
grep -E "^study: [0-9]+ trials in" "$out/err.txt"
awk -v a="$start" -v b="$end" -v n="$trials" -v c="$(nproc)" \
  'BEGIN { printf "bench_study: %d trials, whole process %.1f s wall on %d cores\n", n, b - a, c }'
