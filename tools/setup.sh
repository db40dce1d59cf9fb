#!/usr/bin/env bash
# Installs what is missing (Debian 12 packages), then configures and builds
# rwhe in ./build (Release, binaries in build/bin). Safe to run again.
#   tools/setup.sh            the libraries and the tools: what calibrate needs
#   tools/setup.sh --tests    also the test tools (Catch2, Chromium, clang,
#                             pytest, ...), the Python module, the benchmarks
#                             and the test suite (README, command 2)
#   BUILD_DIR=out tools/setup.sh
set -euo pipefail
cd "$(dirname "$0")/.."

tests=0
case "${1:-}" in
  --tests) tests=1 ;;
  "") ;;
  *) echo "setup: unknown option '$1' (tools/setup.sh [--tests])" >&2; exit 2 ;;
esac

# ViSP: its core and vision modules alone (visp.handeye), not the metapackage
# libvisp-dev, which adds every other module and 185 packages (Coin, Ogre,
# X11, ...): 28 s less of apt on a fresh machine (cmake/visp_core_vision.cmake).
packages=(build-essential cmake ninja-build pkg-config ccache
  libeigen3-dev libopencv-dev libopencv-contrib-dev libvisp-core-dev libvisp-vision-dev libceres-dev
  libapriltag-dev libgsl-dev zlib1g-dev libyaml-cpp-dev libtinyxml2-dev nlohmann-json3-dev libcli11-dev
  gnuplot-nox)  # gnuplot-nox: every plot (study --plot, calibrate --report)
if ((tests)); then
  packages+=(catch2
    jq  # tools/benchmark/bench_scaling.sh
    chromium  # the report tests render report.html in headless Chromium (tests/scenarios/report_test.cc)
    pybind11-dev python3-pybind11 python3-dev python3-numpy python3-pytest python3-venv  # the Python module rwhe (core/python) and its tests (venv: pip install .)
    python3-yaml liburdfdom-tools  # tests/ros: easy_handeye's loaders (PyYAML) and check_urdf
    clang libclang-rt-14-dev)  # the fuzz targets (tests/fuzz, libFuzzer); ASan/UBSan for gcc come with build-essential
fi

. tools/install_debs.sh
install_missing_debs setup "${packages[@]}"

build_dir="${BUILD_DIR:-build}"
# ccache (compiler cache): a rebuild, or CI's fresh clone of the same tree in
# another folder, compiles only what changed. Paths are hashed relative to
# the checkout (CCACHE_BASEDIR), so the clone's folder does not matter.
export CCACHE_BASEDIR="${CCACHE_BASEDIR:-$PWD}"
launcher=()
command -v ccache >/dev/null && launcher=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache -DCMAKE_C_COMPILER_LAUNCHER=ccache)
# Without --tests a new build folder gets the libraries and the tools only;
# one that --tests configured keeps its tests (command 1 after command 2).
options=()
if ((tests)); then
  options=(-DRWHE_BUILD_TESTS=ON -DRWHE_PYTHON=ON -DRWHE_BUILD_BENCHMARKS=ON)
elif [ ! -f "$build_dir/CMakeCache.txt" ]; then
  # A first build of the libraries and tools (README command 1, usually on a
  # machine with an empty ccache): unity builds of the libraries and plugins
  # compile them in about 0.9x the CPU time (CMakeLists.txt, RWHE_UNITY_BUILD).
  options=(-DRWHE_BUILD_TESTS=OFF -DRWHE_PYTHON=OFF -DRWHE_BUILD_BENCHMARKS=OFF
    -DRWHE_UNITY_BUILD=ON)
fi
cmake -S . -B "$build_dir" -G Ninja -DCMAKE_BUILD_TYPE=Release "${launcher[@]}" "${options[@]}" >/dev/null
cmake --build "$build_dir" -j "$(nproc)"

# --- bag2dataset's Python venv (build/venv): rosbags from PyPI over Debian's
# python3, which is left as it is (tools/setup_venv.sh; a no-op once made).
# Nothing compiled needs it; tests/bag and build/bin/bag2dataset do. With
# --tests, or once asked for (build/bin/bag2dataset names the command).
if ((tests)); then
  tools/setup_venv.sh "$build_dir"
fi
