#!/usr/bin/env bash
# CI step after the README's test command: builds rwhe with
# -DRWHE_SANITIZE=ON (AddressSanitizer + UndefinedBehaviorSanitizer, leaks
# included) in ./build-asan and runs the test suite under it. The tests pick
# up tests/sanitizers/lsan.supp themselves (tests/CMakeLists.txt).
#   tools/ci_sanitize.sh          build + the CI selection (below)
#   tools/ci_sanitize.sh --all    build + every test
#   BUILD_DIR=out JOBS=4 tools/ci_sanitize.sh
set -euo pipefail
cd "$(dirname "$0")/.."

build_dir="${BUILD_DIR:-build-asan}"
jobs="${JOBS:-2}"
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
# As in setup.sh: cache hits across checkouts in other folders. -g1 would
# put the build folder into the hash (hash_dir); the debug info's
# compilation folder is then that of the first build, which no report uses
# (they give file:line, relative to the checkout).
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}" CCACHE_NOHASHDIR=true

start=$SECONDS
# -O1 -g1 (line tables: reports still give file:line) compiles in about half
# the time of RelWithDebInfo's -O2 -g under ASan (opencv_solvers.cc: 24 s of
# CPU against 45 s; a Release -O3 compile 11 s).
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DRWHE_SANITIZE=ON "${launcher[@]}" >/dev/null
# rwhe_tests depends on the tools and the test plugin it runs; the benchmarks
# and reproduce are not built.
cmake --build "$build_dir" -j "$jobs" --target rwhe_tests
echo "ci_sanitize: build $((SECONDS - start)) s" >&2

# CI selection: every test but the dataset-scale ones, which repeat the
# code paths of the smaller tests on more data: the reproductions on the
# shared kuka_* / CS_synthetic_* sets and sim_franka, the study tool's runs,
# the all-boards generated-dataset matrix, the Monte-Carlo checks and the
# every-shipped-dataset calibrate run. Under ASan they would take most of the
# step's time (README, Sanitizers). --all runs them too.
exclude='^(kuka_[13]|CS_synthetic_[13]|sim_franka|study tool|generated datasets):'
exclude+='|Monte-Carlo|over seeds and start directions|^rp1_ml (beats|with robot_noise_inverse)'
exclude+='|every shipped dataset prints|every shipped dataset.s report'
# plan --next through the tools over 8 seeds (48 renders and calibrations):
# the plan, make_dataset --robot-poses and calibrate paths it chains run in
# plan_test's and simulator_test's cases here.
exclude+='|^plan: --next.s 3 poses beat'
# Rendering and detecting many coded-board views, and screening 200 views:
# 630 of the step's 1420 s of test time under ASan. The same renderer,
# occluder, detectors and screening run here in their smaller tests
# (rendering a coded board is deterministic, with or without an occluder;
# AprilTag grid and families; the chessboard frontend's corners; screening:
# rwhe.li's leave-one-out sums); the main suite runs these four.
exclude+='|^ChArUco and AprilTag corners detected in rendered views|^an occluder hides corners'
exclude+='|^the same options write the same bytes, and occluded views|^screening: 200 views'
# The install test builds a project without the sanitizer flags against the
# installed (instrumented) libraries: it cannot link; it runs in the main suite.
exclude+='|^install: '
# The Python module is not built with RWHE_SANITIZE (an instrumented
# extension cannot load into an uninstrumented python): no python tests.
exclude+='|^python: '
[ "${1:-}" = --all ] && exclude=''

start=$SECONDS
ctest --test-dir "$build_dir" --output-on-failure -j "$jobs" ${exclude:+-E "$exclude"}
echo "ci_sanitize: tests $((SECONDS - start)) s" >&2
