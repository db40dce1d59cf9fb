#!/usr/bin/env bash
# The study's benchmark: 1000 trials of the study's methods at one pixel
# sigma (0.5 px, the study's robot noise) on CS_synthetic_3, on every core.
# Prints the wall time and where the time goes (per trial: the noisy problem
# with its PnP, then each method's solve, in wall time per thread), and the
# whole process' CPU time (user + sys; with /usr/bin/time), which a shared
# machine does not inflate as it does the wall.
#   tools/benchmark/bench_study.sh [path/to/CS_synthetic_3/dataset.yaml] [trials]
set -euo pipefail
cd "$(dirname "$0")/../.."
dataset="${1:-../shared/datasets/CS_synthetic_3/dataset.yaml}"
trials="${2:-1000}"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
timer=()
if [ -x /usr/bin/time ]; then timer=(/usr/bin/time -f "%U %S" -o "$out/cpu.txt"); fi
start=$(date +%s.%N)
"${timer[@]}" build/bin/study --dataset "$dataset" --methods study --trials "$trials" \
  --pixel-sigma 0.5 --robot-noise study --json "$out/run.json" >"$out/table.txt" 2>"$out/err.txt"
end=$(date +%s.%N)
grep -E "^study: [0-9]+ trials in" "$out/err.txt"
cpu=""
if [ -s "$out/cpu.txt" ]; then
  cpu=$(awk -v n="$trials" '{ printf ", %.1f s CPU (%.1f ms per trial, the detection included)",
    $1 + $2, 1000 * ($1 + $2) / n }' "$out/cpu.txt")
fi
awk -v a="$start" -v b="$end" -v n="$trials" -v c="$(nproc)" -v cpu="$cpu" \
  'BEGIN { printf "bench_study: %d trials, whole process %.1f s wall on %d cores%s; load average %s\n",
    n, b - a, c, cpu, "'"$(cut -d' ' -f1-3 /proc/loadavg)"'" }'
