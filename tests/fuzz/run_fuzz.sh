#!/bin/sh
# Builds (if needed) and runs the parsers' libFuzzer targets, each for N
# seconds (default 60), on a copy of its seed corpus (corpus/<target>), so
# that the repository is not written. Fails on any finding: an exception
# other than rwhe::InputError, a crash, a sanitizer report, a leak, a
# timeout (> 10 s for one input) or more than 2 GB of memory. Findings are
# kept as crash-*/timeout-*/oom-* files in the work folder it prints.
#   tests/fuzz/run_fuzz.sh [seconds]     (env: BUILD_DIR, default build-fuzz;
#                                         FUZZ_TARGETS to run a subset;
#                                         FUZZ_JOBS at a time, default 2; TMPDIR)
set -eu
seconds=${1:-60}
root=$(cd "$(dirname "$0")/../.." && pwd)
build=$(mkdir -p "${BUILD_DIR:-$root/build-fuzz}" && cd "${BUILD_DIR:-$root/build-fuzz}" && pwd)
targets=${FUZZ_TARGETS:-"fuzz_manifest fuzz_pose_file fuzz_board_file fuzz_camera_file"}

if [ ! -f "$build/build.ninja" ]; then
  launcher=""
  command -v ccache >/dev/null && launcher="-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache"
  # shellcheck disable=SC2086
  CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DRWHE_FUZZ=ON \
    -DCMAKE_BUILD_TYPE=RelWithDebInfo $launcher >/dev/null
fi
# As in tools/setup.sh: cache hits from a checkout in another folder.
CCACHE_BASEDIR=${CCACHE_BASEDIR:-$root} CCACHE_NOHASHDIR=true
export CCACHE_BASEDIR CCACHE_NOHASHDIR
# shellcheck disable=SC2086
cmake --build "$build" -j2 --target $targets

work=$(mktemp -d "${TMPDIR:-/tmp}/rwhe_fuzz_run.XXXXXX")
jobs=${FUZZ_JOBS:-2}
echo "run_fuzz: ${seconds} s per target, $jobs at a time, work folder $work"

# One target: its verdict in $work/$t/verdict, its summary line printed.
run_one() {
  t=$1
  mkdir -p "$work/$t/corpus" "$work/$t/findings"
  cp "$root/tests/fuzz/corpus/$t/"* "$work/$t/corpus/"
  # The seeds are a few hundred bytes; 4 KiB leaves room to grow and keeps runs fast.
  case $t in
    fuzz_manifest | fuzz_board_file) dict=yaml.dict ;;
    fuzz_camera_file) dict=camera.dict ;;
    *) dict=pose.dict ;;
  esac
  if (cd "$work/$t/findings" &&
      UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
      ASAN_OPTIONS=detect_leaks=1:abort_on_error=0 \
      "$build/bin/$t" -max_total_time="$seconds" -max_len=4096 -timeout=10 \
        -rss_limit_mb=2048 -print_final_stats=1 -dict="$root/tests/fuzz/$dict" \
        "$work/$t/corpus" \
        >"$work/$t/log.txt" 2>&1); then
    echo "run_fuzz: $t: no finding ($(grep -c . "$work/$t/log.txt") log lines," \
         "$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$work/$t/log.txt" | grep -o '[0-9]*$') runs)"
    echo ok >"$work/$t/verdict"
  else
    echo "run_fuzz: $t: FINDING; log $work/$t/log.txt, input(s):" \
         "$(ls "$work/$t/findings" | tr '\n' ' ')"
    tail -40 "$work/$t/log.txt"
    echo finding >"$work/$t/verdict"
  fi
}

# The targets run $jobs at a time (CI: one per core), each for $seconds.
running=0
for t in $targets; do
  run_one "$t" &
  running=$((running + 1))
  if [ "$running" -ge "$jobs" ]; then
    wait
    running=0
  fi
done
wait
status=0
for t in $targets; do
  [ "$(cat "$work/$t/verdict" 2>/dev/null)" = ok ] || status=1
done
[ "$status" -eq 0 ] && rm -rf "$work"
exit "$status"
