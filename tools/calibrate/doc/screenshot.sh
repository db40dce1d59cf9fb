#!/usr/bin/env bash
# Regenerates report_kuka_1.jpg, the README's picture of calibrate --report:
# kuka_1 (../shared/datasets) calibrated with every method, its report.html
# rendered by headless Chromium at 1280 x 900 CSS px (its first screen: the
# verdict, X with its 1-sigma, the held-out error), 0.75 scale (960 px).
#   tools/calibrate/doc/screenshot.sh [BUILD_DIR]
set -euo pipefail
cd "$(dirname "$0")/../../.."
build="${1:-build}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
"$build/bin/calibrate" --dataset ../shared/datasets/kuka_1 --quiet --report "$work/report" >/dev/null
chromium --headless --no-sandbox --disable-gpu --hide-scrollbars --user-data-dir="$work/profile" \
  --force-device-scale-factor=0.75 --window-size=1280,900 \
  --screenshot="$PWD/tools/calibrate/doc/report_kuka_1.jpg" "file://$work/report/report.html" \
  2>/dev/null
echo "tools/calibrate/doc/report_kuka_1.jpg written"
