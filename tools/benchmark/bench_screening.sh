#!/usr/bin/env bash
# The outlier screening's cost on a large pose-only set: generates an
# eye-in-hand pose-only dataset of N views (default 3000; camera poses with
# PnP-like noise, robot poses with 0.1 mm / 0.01 deg noise, and --outliers
# views whose robot pose is shifted by 5 mm, which the motion
# consistency check lets through), then runs
#   calibrate --methods M --no-holdout --timings
# with and without --keep-all-views, and prints the wall, CPU (user + sys)
# and peak RSS of both, each stage's time, the views dropped and the ratio
# (issue 23: screening at most 3x --keep-all-views).
#
#   tools/benchmark/bench_screening.sh [--views N] [--outliers K] [--methods M] [--repeat R]
#                                      [--calibrate PATH] [--keep DIR]
#
#   --views     views of the generated set (default 3000)
#   --outliers  views with a 5 mm robot-pose shift (default 3)
#   --methods   calibrate --methods (default rwhe.li,rwhe.shah: linear in the
#               views, so that the screening's own cost shows)
#   --repeat    runs of each configuration; the median is printed (default 1)
#   --calibrate the calibrate binary (default build/bin/calibrate)
#   --keep DIR  write the dataset into DIR (kept) instead of a temporary folder
#
# Needs python3 (standard library only), jq and /usr/bin/time.
set -euo pipefail
cd "$(dirname "$0")/../.."
views=3000
outliers=3
methods="rwhe.li,rwhe.shah"
repeat=1
calibrate=build/bin/calibrate
keep=""
while [[ $# -gt 0 ]]; do
  case "$1" in
    --views) views="$2"; shift ;;
    --outliers) outliers="$2"; shift ;;
    --methods) methods="$2"; shift ;;
    --repeat) repeat="$2"; shift ;;
    --calibrate) calibrate="$2"; shift ;;
    --keep) keep="$2"; shift ;;
    *) echo "bench_screening: unknown option $1 (see the header of $0)" >&2; exit 2 ;;
  esac
  shift
done
for tool in python3 jq /usr/bin/time "$calibrate"; do
  command -v "$tool" >/dev/null || { echo "bench_screening: $tool not found" >&2; exit 2; }
done
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
dir="${keep:-$tmp/poses_$views}"
mkdir -p "$dir"

if [[ ! -f "$dir/dataset.yaml" ]]; then
  python3 - "$dir" "$views" "$outliers" <<'PY'
import math, random, sys

out, n, n_bad = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
rng = random.Random(1)

def rot(axis, angle):
    x, y, z = axis
    s = math.sqrt(x * x + y * y + z * z)
    x, y, z = x / s, y / s, z / s
    c, si, v = math.cos(angle), math.sin(angle), 1 - math.cos(angle)
    return [[c + x * x * v, x * y * v - z * si, x * z * v + y * si],
            [y * x * v + z * si, c + y * y * v, y * z * v - x * si],
            [z * x * v - y * si, z * y * v + x * si, c + z * z * v]]

def mul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(4)) for j in range(4)] for i in range(4)]

def rigid(r, t):
    return [r[0] + [t[0]], r[1] + [t[1]], r[2] + [t[2]], [0.0, 0.0, 0.0, 1.0]]

def inv(m):
    r = [[m[j][i] for j in range(3)] for i in range(3)]
    t = [-sum(r[i][k] * m[k][3] for k in range(3)) for i in range(3)]
    return rigid(r, t)

def noisy(m, deg, metres):
    axis = [rng.gauss(0, 1) for _ in range(3)]
    d = rigid(rot(axis, math.radians(rng.gauss(0, deg))), [rng.gauss(0, metres) for _ in range(3)])
    return mul(m, d)

def look_at(eye, target):  # cam_from_world of a camera at eye looking at target
    z = [target[i] - eye[i] for i in range(3)]
    s = math.sqrt(sum(c * c for c in z)); z = [c / s for c in z]
    up = [0.0, -1.0, 0.0] if abs(z[1]) < 0.9 else [1.0, 0.0, 0.0]
    x = [up[1] * z[2] - up[2] * z[1], up[2] * z[0] - up[0] * z[2], up[0] * z[1] - up[1] * z[0]]
    s = math.sqrt(sum(c * c for c in x)); x = [c / s for c in x]
    y = [z[1] * x[2] - z[2] * x[1], z[2] * x[0] - z[0] * x[2], z[0] * x[1] - z[1] * x[0]]
    world_from_cam = [[x[0], y[0], z[0], eye[0]], [x[1], y[1], z[1], eye[1]],
                      [x[2], y[2], z[2], eye[2]], [0.0, 0.0, 0.0, 1.0]]
    return inv(world_from_cam)

X = rigid(rot([0.2, -0.3, 1.0], math.radians(30)), [0.04, -0.02, 0.09])   # tool_from_cam
Z = rigid(rot([0.0, 0.0, 1.0], math.radians(-90)), [0.65, 0.1, -0.02])    # base_from_target
robot, cams = [], []
bad = set(rng.sample(range(n), n_bad)) if n_bad else set()
centre = [0.12, 0.08, 0.0]  # board centre, target frame (z into the board)
for i in range(n):
    d = rng.uniform(0.35, 0.6)
    tilt = math.radians(rng.uniform(0, 35))
    phi = rng.uniform(0, 2 * math.pi)
    eye = [centre[0] + d * math.sin(tilt) * math.cos(phi),
           centre[1] + d * math.sin(tilt) * math.sin(phi), -d * math.cos(tilt)]
    cam_from_target = mul(rigid(rot([0, 0, 1], math.radians(rng.uniform(-45, 45))), [0, 0, 0]),
                          look_at(eye, centre))
    base_from_tool = mul(mul(Z, inv(cam_from_target)), inv(X))
    base_from_tool = noisy(base_from_tool, 0.01, 1e-4)
    if i in bad:
        base_from_tool[0][3] += 0.005
    robot.append(base_from_tool)
    cams.append(noisy(cam_from_target, 0.05, 3e-4))

def write(path, poses):
    with open(path, "w") as f:
        for m in poses:
            f.write(" ".join("%.9f" % m[i][j] for i in range(4) for j in range(4)) + "\n")

write(out + "/RobotPoses.txt", robot)
write(out + "/CameraPoses.txt", cams)
def mat(m):
    return "[" + ", ".join("[" + ", ".join("%.9f" % v for v in row) + "]" for row in m) + "]"
with open(out + "/dataset.yaml", "w") as f:
    f.write("# tools/benchmark/bench_screening.sh: %d pose-only views, %d shifted by 5 mm (%s)\n"
            % (n, n_bad, ", ".join(str(i + 1) for i in sorted(bad))))
    f.write("name: poses_%d\nsetup: eye_in_hand\n" % n)
    f.write("robot_poses: {file: RobotPoses.txt, format: matrix4x4_rowmajor, "
            "frame: base_from_tool, units: m}\n")
    f.write("camera_poses: {file: CameraPoses.txt, format: matrix4x4_rowmajor, "
            "frame: cam_from_target, units: m}\n")
    f.write("ground_truth:\n  tool_from_cam: %s\n  base_from_target: %s\n" % (mat(X), mat(Z)))
PY
fi

rows="$tmp/rows.tsv"  # config run kind name value
: >"$rows"
for config in "screening" "--keep-all-views"; do
  extra=()
  [[ $config == "--keep-all-views" ]] && extra=(--keep-all-views)
  for ((r = 1; r <= repeat; ++r)); do
    echo "bench_screening: calibrate --methods $methods --no-holdout ${extra[*]} on $views views ($r/$repeat)" >&2
    json="$tmp/run.json"
    /usr/bin/time -f "%e %U %S %M" -o "$tmp/time.txt" "$calibrate" --dataset "$dir/dataset.yaml" \
      --methods "$methods" --no-holdout "${extra[@]}" --quiet --timings --json "$json" \
      >"$tmp/out.txt" 2>"$tmp/err.txt" || { cat "$tmp/err.txt" >&2; exit 1; }
    read -r wall user sys rss_kb <"$tmp/time.txt"
    {
      printf '%s\t%s\tprocess\twall s\t%s\n' "$config" "$r" "$wall"
      printf '%s\t%s\tprocess\tCPU s\t%s\n' "$config" "$r" "$(awk -v u="$user" -v s="$sys" 'BEGIN { print u + s }')"
      printf '%s\t%s\tprocess\tpeak RSS MB\t%s\n' "$config" "$r" "$(awk -v k="$rss_kb" 'BEGIN { print k / 1024 }')"
      printf '%s\t%s\tprocess\tviews used\t%s\n' "$config" "$r" "$(jq '[.views.list[] | select(.used)] | length' "$json")"
      jq -r --arg c "$config" --arg r "$r" '.timings_ms[] | [$c, $r, "stage", .stage, (.ms / 1000)] | @tsv' "$json"
    } >>"$rows"
  done
done

echo "bench_screening: $views pose-only views ($outliers planted outliers), --methods $methods" \
  "--no-holdout, $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg) at the end;" \
  "median of $repeat"
awk -F'\t' '
  function median(list,   n, a, i, j, t) {
    n = split(list, a, " ")
    for (i = 1; i <= n; ++i) for (j = i + 1; j <= n; ++j) if (a[j] + 0 < a[i] + 0) { t = a[i]; a[i] = a[j]; a[j] = t }
    return n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2
  }
  {
    key = $3 SUBSEP $4
    if (!(key in seen)) { seen[key] = 1; order[++nk] = key }
    values[key, $1] = values[key, $1] " " $5
  }
  END {
    printf "  %-34s %12s %18s %8s\n", "", "screening", "--keep-all-views", "ratio"
    for (k = 1; k <= nk; ++k) {
      split(order[k], p, SUBSEP)
      a = values[order[k], "screening"]; b = values[order[k], "--keep-all-views"]
      ma = a == "" ? "" : median(a); mb = b == "" ? "" : median(b)
      label = (p[1] == "stage" ? p[2] " s" : p[2])
      ratio = (ma != "" && mb != "" && mb + 0 > 0 && p[2] != "views used") ? sprintf("%.2f", ma / mb) : ""
      fmt = (p[2] == "views used") ? "%d" : "%.3f"
      printf "  %-34s %12s %18s %8s\n", label, ma == "" ? "-" : sprintf(fmt, ma), mb == "" ? "-" : sprintf(fmt, mb), ratio
    }
  }' "$rows"
