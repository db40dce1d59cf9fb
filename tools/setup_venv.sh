#!/usr/bin/env bash
# Makes BUILD_DIR/venv (default ./build/venv): a Python venv over Debian's
# python3 (--system-site-packages: numpy and PyYAML from Debian) holding
# what bag2dataset needs from PyPI (tools/bag2dataset/requirements.txt:
# rosbags). Debian's own Python is never changed. Safe to run again: a venv
# that already imports the pinned rosbags is left as it is.
#   tools/setup_venv.sh            ./build/venv
#   tools/setup_venv.sh out        ./out/venv
set -euo pipefail
cd "$(dirname "$0")/.."
build_dir="${1:-${BUILD_DIR:-build}}"
venv="$build_dir/venv"
req=tools/bag2dataset/requirements.txt
want=$(sed -n 's/^rosbags==\([^ ;]*\).*/\1/p' "$req")

if [ -x "$venv/bin/python" ] &&
   "$venv/bin/python" -c "import sys, importlib.metadata as m, numpy, yaml, rosbags.highlevel; sys.exit(m.version('rosbags') != '$want')" 2>/dev/null; then
  exit 0
fi

# Debian's pieces: venv (ensurepip), numpy, PyYAML.
. tools/install_debs.sh
install_missing_debs setup_venv python3-venv python3-numpy python3-yaml

echo "setup_venv: making $venv (rosbags $want for bag2dataset)" >&2
mkdir -p "$build_dir"
rm -rf "$venv"
/usr/bin/python3 -m venv --system-site-packages "$venv"
"$venv/bin/python" -m pip install -q --disable-pip-version-check --no-input -r "$req" >&2
"$venv/bin/python" -c "import rosbags.highlevel" 
