#!/usr/bin/env bash
# Times README command 1 on a fresh Debian 12 (issue 24): a debootstrap
# chroot of bookworm (minbase) with what a new machine has before any setup
# (build-essential, cmake, ninja-build, git, python3), a clean clone of this
# checkout's HEAD, and the README's first command run verbatim inside it.
# Needs root and debootstrap (apt-get install debootstrap); downloads the
# packages from deb.debian.org, so the apt part depends on the network.
#   sudo tools/benchmark/fresh_machine.sh [WORK_DIR]    (default /tmp/rwhe_fresh)
# Prints the whole command's wall time, its apt part (until the build
# starts) and the build's wall and CPU time (from the build's .ninja_log).
# Stop other work on the machine first: the build is most of the time.
set -euo pipefail
repo="$(cd "$(dirname "$0")/../.." && pwd)"
work="${1:-/tmp/rwhe_fresh}"
[ "$(id -u)" -eq 0 ] || { echo "fresh_machine: run as root (chroot, mount)" >&2; exit 2; }
command -v debootstrap >/dev/null ||
  { echo "fresh_machine: needs debootstrap (apt-get install debootstrap)" >&2; exit 2; }
base="$work/base"
if [ ! -x "$base/usr/bin/cmake" ]; then
  rm -rf "$base"
  debootstrap --variant=minbase bookworm "$base" http://deb.debian.org/debian >/dev/null
  cp /etc/resolv.conf "$base/etc/resolv.conf"
  mount -t proc proc "$base/proc"
  chroot "$base" bash -c "apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install \
    -y -qq --no-install-recommends build-essential cmake ninja-build git python3 \
    ca-certificates >/dev/null"
  umount "$base/proc"
fi
trial="$work/trial"
rm -rf "$trial"
cp -a "$base" "$trial"
cleanup() { umount "$trial/dev/pts" "$trial/dev" "$trial/proc" 2>/dev/null || true; }
trap cleanup EXIT
mount -t proc proc "$trial/proc"
mount --bind /dev "$trial/dev"
mount --bind /dev/pts "$trial/dev/pts"
git clone -q "$repo" "$trial/root/rwhe"
cmd=$(grep -A1 '^# 1\.' "$trial/root/rwhe/README.md" | tail -1)
echo "fresh_machine: $cmd" >&2
start=$(date +%s.%N)
chroot "$trial" bash -c "cd /root/rwhe && $cmd" >"$work/trial.log" 2>&1 ||
  { echo "fresh_machine: the command failed; see $work/trial.log" >&2; exit 1; }
end=$(date +%s.%N)
python3 - "$trial/root/rwhe/build/.ninja_log" "$start" "$end" <<'PY'
import os, sys
rows = [l.split("\t") for l in open(sys.argv[1]) if not l.startswith("#")]
first = min(int(r[0]) for r in rows); last = max(int(r[1]) for r in rows)
build = (last - first) / 1000; cpu = sum(int(r[1]) - int(r[0]) for r in rows) / 1000
total = float(sys.argv[3]) - float(sys.argv[2])
built = os.path.getmtime(sys.argv[1]) - build - float(sys.argv[2])
print(f"README command 1: {total:.0f} s wall; before the build (apt, configure) {built:.0f} s; "
      f"build {build:.0f} s wall, {cpu:.0f} s of compile and link (ninja); "
      f"the calibration {total - built - build:.0f} s")
PY
