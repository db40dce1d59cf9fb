#!/usr/bin/env bash
# How calibrate's stages and solves grow with the number of views: renders
# chessboard datasets of 10, 30, 100 and 300 views with make_dataset (one
# seed, so the smaller sets are the larger ones' first views) into a
# temporary folder, runs `calibrate --methods all --timings --json` on each
# and prints, per stage and per method, the wall time, the process's CPU
# time over the stage (every thread; the JSON's cpu_ms), the peak RSS at the
# stage's end and the growth exponent between the two largest sets (t ~ n^e;
# n log n is e = 1.19 from 100 to 300 views). Marked with '!': e above 1.3
# and at least 50 ms on the largest set. Then the ratio of the largest set's
# wall and CPU time to the 30-view set's (issue 23: 300 views within 12x the
# 30-view wall time) and, with --markdown, the stage table as the README's
# Speed section has it.
#
#   tools/benchmark/bench_scaling.sh [--no-holdout] [--width W --height H] [--views "10 30 100 300"]
#
#   --no-holdout  also run every set with calibrate --no-holdout
#   --width, --height  image size (default 1280 x 960; fx scales with the width)
#   --keep DIR    render the datasets into DIR (kept) instead of a temporary folder;
#                 sets already there (DIR/views_N/dataset.yaml) are reused
#   --markdown    also print the stage table (wall s, CPU s, peak RSS) in Markdown
#
# The outlier screening on 3000 pose-only views: bench_screening.sh.
#
# Needs build/bin/{make_dataset,calibrate}, jq and /usr/bin/time. The
# calibrate runs use every core (its default); others' load on the machine
# shows in the wall times, so the load average is printed with the table.
set -euo pipefail
cd "$(dirname "$0")/../.."
views="10 30 100 300"
width=1280
height=960
no_holdout=0
markdown=0
keep=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --no-holdout) no_holdout=1 ;;
    --width) width="$2"; shift ;;
    --height) height="$2"; shift ;;
    --views) views="$2"; shift ;;
    --keep) keep="$2"; shift ;;
    --markdown) markdown=1 ;;
    *) echo "bench_scaling: unknown option $1 (see the header of $0)" >&2; exit 2 ;;
  esac
  shift
done
for tool in jq /usr/bin/time build/bin/make_dataset build/bin/calibrate; do
  command -v "$tool" >/dev/null || { echo "bench_scaling: $tool not found" >&2; exit 2; }
done
fx=$(awk -v w="$width" 'BEGIN { printf "%.0f", 900 * w / 1024 }')  # make_dataset's field of view
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
data="${keep:-$tmp}"
rows="$tmp/rows.tsv"  # config views kind name ms rss_mb (kind "cpu": a stage's CPU ms)
: >"$rows"

configs=("all")
[[ $no_holdout == 1 ]] && configs+=("all --no-holdout")
for n in $views; do
  dir="$data/views_$n"
  if [[ ! -f "$dir/dataset.yaml" ]]; then
    echo "bench_scaling: rendering $n views of ${width}x${height}" >&2
    build/bin/make_dataset --out "$dir" --views "$n" --seed 1 --width "$width" --height "$height" \
      --fx "$fx" --force >"$tmp/make_$n.txt"
  fi
  for config in "${configs[@]}"; do
    echo "bench_scaling: calibrate --methods $config on $n views" >&2
    json="$tmp/run.json"
    # shellcheck disable=SC2086  # $config is a list of options
    /usr/bin/time -f "%e %U %S %M" -o "$tmp/time.txt" build/bin/calibrate --dataset "$dir/dataset.yaml" \
      --methods $config --quiet --timings --json "$json" >"$tmp/out.txt" 2>"$tmp/err.txt"
    read -r wall user sys rss_kb <"$tmp/time.txt"
    {
      jq -r --arg c "$config" --arg n "$n" \
        '.timings_ms[] | [$c, $n, "stage", .stage, .ms, (.peak_rss_mb // "-")] | @tsv' "$json"
      jq -r --arg c "$config" --arg n "$n" \
        '.timings_ms[] | select(.cpu_ms != null) | [$c, $n, "cpu", .stage, .cpu_ms, "-"] | @tsv' \
        "$json"
      jq -r --arg c "$config" --arg n "$n" \
        '.results[] | [$c, $n, "solve", .method, .time_ms, "-"],
           (select(.holdout != null) | [$c, $n, "folds", .method, .holdout.time_ms, "-"])
         | @tsv' "$json"
      printf '%s\t%s\tprocess\ttotal (/usr/bin/time)\t%s\t%s\n' "$config" "$n" \
        "$(awk -v s="$wall" 'BEGIN { print 1000 * s }')" \
        "$(awk -v k="$rss_kb" 'BEGIN { print k / 1024 }')"
      printf '%s\t%s\tcpu\ttotal (/usr/bin/time)\t%s\t-\n' "$config" "$n" \
        "$(awk -v u="$user" -v s="$sys" 'BEGIN { print 1000 * (u + s) }')"
      printf '%s\t%s\tprocess\tviews used\t%s\t-\n' "$config" "$n" \
        "$(jq '[.views.list[] | select(.used)] | length' "$json")"
    } >>"$rows"
  done
done

echo "bench_scaling: ${width}x${height} chessboard 9x6 (make_dataset --seed 1), $(nproc) cores," \
  "load average $(cut -d' ' -f1-3 /proc/loadavg) at the end"
awk -F'\t' -v views="$views" -v markdown="$markdown" '
  BEGIN { nv = split(views, v, " ") }
  {
    key = $1 SUBSEP $3 SUBSEP $4
    if (!(key in seen)) { seen[key] = 1; order[++nk] = key }
    ms[key, $2] = $5; rss[key, $2] = $6
    if (!($1 in cseen)) { cseen[$1] = 1; corder[++nc] = $1 }
  }
  function exponent(key,   a, b) {
    a = ms[key, v[nv - 1]]; b = ms[key, v[nv]]
    if (nv < 2 || a == "" || b == "" || a <= 0 || b <= 0) return "-"
    return sprintf("%.2f", log(b / a) / log(v[nv] / v[nv - 1]))
  }
  function row(key, label, what,   i, e, x, mark) {
    printf "  %-34s", label
    for (i = 1; i <= nv; ++i) {
      x = (what == "rss") ? rss[key, v[i]] : ms[key, v[i]]
      if (x == "" || x == "-") printf " %10s", "-"
      else if (what == "rss") printf " %10.1f", x
      else if (what == "count") printf " %10d", x
      else printf " %10.3f", x / 1000
    }
    if (what == "s") {
      e = exponent(key)
      mark = (e != "-" && e + 0 > 1.3 && ms[key, v[nv]] >= 50) ? " !" : ""
      printf " %7s%s", e, mark
    }
    printf "\n"
  }
  function header(title, unit,   i) {
    printf "\n  %-34s", title
    for (i = 1; i <= nv; ++i) printf " %10s", v[i] " v"
    if (unit == "s") printf " %7s", "exp"
    printf "\n"
  }
  END {
    for (c = 1; c <= nc; ++c) {
      config = corder[c]
      printf "\ncalibrate --methods %s\n", config
      header("wall s per stage", "s")
      for (k = 1; k <= nk; ++k) {
        split(order[k], p, SUBSEP)
        if (p[1] != config) continue
        if (p[2] == "stage" || (p[2] == "process" && p[3] != "views used")) row(order[k], p[3], "s")
      }
      row(config SUBSEP "process" SUBSEP "views used", "views used", "count")
      header("CPU s per stage (every thread)", "s")
      for (k = 1; k <= nk; ++k) {
        split(order[k], p, SUBSEP)
        if (p[1] == config && p[2] == "cpu") row(order[k], p[3], "s")
      }
      header("peak RSS MB at the stage end", "rss")
      for (k = 1; k <= nk; ++k) {
        split(order[k], p, SUBSEP)
        if (p[1] != config) continue
        if (p[2] == "stage" || (p[2] == "process" && p[3] != "views used")) row(order[k], p[3], "rss")
      }
      # The largest set against the 30-view one (issue 23: 300 views within
      # 12x the 30-view wall time).
      wall_key = config SUBSEP "process" SUBSEP "total (/usr/bin/time)"
      cpu_key = config SUBSEP "cpu" SUBSEP "total (/usr/bin/time)"
      if (ms[wall_key, 30] > 0 && v[nv] != 30) {
        printf "\n  %s views against 30: %.1fx the wall time, %.1fx the CPU time\n", v[nv],
          ms[wall_key, v[nv]] / ms[wall_key, 30], ms[cpu_key, v[nv]] / ms[cpu_key, 30]
      }
      if (markdown) {
        printf "\n| views |"
        for (i = 1; i <= nv; ++i) printf " %s |", v[i]
        printf " exponent %s -> %s |\n|---|", v[nv - 1], v[nv]
        for (i = 1; i <= nv + 1; ++i) printf "---|"
        printf "\n"
        for (k = 1; k <= nk; ++k) {
          split(order[k], p, SUBSEP)
          if (p[1] != config || p[2] != "stage") continue
          cpu = config SUBSEP "cpu" SUBSEP p[3]
          printf "| %s, s wall / CPU |", p[3]
          for (i = 1; i <= nv; ++i) printf " %.2f / %.2f |", ms[order[k], v[i]] / 1000, ms[cpu, v[i]] / 1000
          printf " %s / %s |\n", exponent(order[k]), exponent(cpu)
        }
        printf "| total, s wall / CPU |"
        for (i = 1; i <= nv; ++i) printf " %.1f / %.1f |", ms[wall_key, v[i]] / 1000, ms[cpu_key, v[i]] / 1000
        printf " %s / %s |\n", exponent(wall_key), exponent(cpu_key)
        printf "| peak RSS after detection / at the end, MB |"
        for (i = 1; i <= nv; ++i) printf " %.0f / %.0f |", rss[config SUBSEP "stage" SUBSEP "detecting boards", v[i]], rss[wall_key, v[i]]
        printf " |\n"
      }
      header("solve s per method", "s")
      for (k = 1; k <= nk; ++k) {
        split(order[k], p, SUBSEP)
        if (p[1] == config && p[2] == "solve") row(order[k], p[3], "s")
      }
      has_folds = 0
      for (k = 1; k <= nk; ++k) { split(order[k], p, SUBSEP); if (p[1] == config && p[2] == "folds") has_folds = 1 }
      if (!has_folds) continue
      header("held-out folds s per method", "s")
      for (k = 1; k <= nk; ++k) {
        split(order[k], p, SUBSEP)
        if (p[1] == config && p[2] == "folds") row(order[k], p[3], "s")
      }
    }
  }' "$rows"
