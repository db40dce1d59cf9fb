#!/usr/bin/env python3
"""plan --next end to end, through the tools a user runs (issue 25).

A dataset made by make_dataset (sim_chessboard by default) cut to its first
--have views is the user's data. Per seed s:
  1. plan --dataset CUT --next K --seed s proposes K poses (its camera
     calibrated from the cut's images, X and Z from its ground_truth);
  2. make_dataset renders them (--robot-poses, --seed s) and renders K
     poses of its own (--views K, --seed s): the same scene, options and
     seed, so the same reach and noise;
  3. each set of K views is added to the cut's views and calibrated
     (calibrate --methods M --no-holdout, and with --recommended also the
     default run's recommended method), its X held against the ground
     truth.
With --plan-from-estimate plan sees the cut without its ground_truth and
plans from its own calibration of the cut, as for a user's data.
Counted: the seeds where the planned views' X is nearer the truth than the
random views' (translation, and rotation). --min-wins N makes it a test:
exit 1 when fewer than N seeds are won.

  tools/benchmark/bench_plan_next.py --bin build/bin --seeds 100   # seeds 2-101

Only Python's standard library and PyYAML (Debian's python3-yaml).
"""

import argparse
import json
import math
import os
import shutil
import subprocess
import sys

import yaml


def run(cmd):
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        sys.exit("bench_plan_next: %s failed (exit %d):\n%s" % (" ".join(cmd), r.returncode,
                                                               r.stderr.strip()))
    return r.stdout


def pose_lines(path):
    """The pose file's data lines (its comments and blank lines dropped)."""
    with open(path) as f:
        return [l for l in f if l.strip() and not l.lstrip().startswith("#")]


def manifest(folder):
    with open(os.path.join(folder, "dataset.yaml")) as f:
        return yaml.safe_load(f)


def write_dataset(out, base, parts):
    """A dataset in `out`: base's manifest (board, setup, ground truth...)
    with the images and robot poses of `parts`, a list of (folder, count):
    the first `count` views of each folder in turn, by relative path."""
    os.makedirs(out, exist_ok=True)
    m = dict(base)
    images, poses = [], []
    for folder, count in parts:
        d = manifest(folder)
        if d["robot_poses"]["format"] != "matrix4x4_rowmajor" or d["robot_poses"].get(
                "units", "m") != "m":
            sys.exit("bench_plan_next: %s: robot poses must be matrix4x4_rowmajor in m "
                     "(make_dataset's)" % folder)
        lines = pose_lines(os.path.join(folder, d["robot_poses"]["file"]))
        if len(d["images"]) < count or len(lines) < count:
            sys.exit("bench_plan_next: %s has %d views, %d needed" %
                     (folder, min(len(d["images"]), len(lines)), count))
        rel = os.path.relpath(folder, out)
        images += [os.path.join(rel, name) for name in d["images"][:count]]
        poses += lines[:count]
    m["images"] = images
    m["name"] = os.path.basename(out)
    m["robot_poses"] = dict(base["robot_poses"], file="RobotPosesVec.txt")
    with open(os.path.join(out, "RobotPosesVec.txt"), "w") as f:
        f.writelines(poses)
    with open(os.path.join(out, "dataset.yaml"), "w") as f:
        yaml.safe_dump(m, f, sort_keys=False)


def x_errors(x, truth):
    """X's translation error (mm) and rotation error (deg) against the truth."""
    t = 1e3 * math.sqrt(sum((x[i][3] - truth[i][3]) ** 2 for i in range(3)))
    # trace(R_x^T R_truth)
    tr = sum(x[i][j] * truth[i][j] for i in range(3) for j in range(3))
    r = math.degrees(math.acos(max(-1.0, min(1.0, 0.5 * (tr - 1)))))
    return t, r


def calibrate(bin_dir, dataset, method, recommended, extra):
    """{name: (e_t mm, e_R deg)} of the method (and 'recommended')."""
    truth = manifest(dataset)["ground_truth"]["tool_from_cam"]
    out = {}
    js = os.path.join(dataset, "result.json")
    run([os.path.join(bin_dir, "calibrate"), "--dataset", dataset, "--methods", method,
         "--no-holdout", "--threads", "1", "--quiet", "--json", js] + extra)
    with open(js) as f:
        results = json.load(f)["results"]
    x = [r for r in results if r["method"] == method and r["status"] == "ok"]
    if not x:
        sys.exit("bench_plan_next: %s: %s gave no result" % (dataset, method))
    out[method] = x_errors(x[0]["tool_from_cam"], truth)
    if recommended:
        run([os.path.join(bin_dir, "calibrate"), "--dataset", dataset, "--threads", "1",
             "--quiet", "--json", js] + extra)
        with open(js) as f:
            rec = json.load(f)["recommended"]
        out["recommended"] = x_errors(rec["tool_from_cam"]["matrix"], truth)
        out["recommended_method"] = rec["method"]
    return out


def median(v):
    s = sorted(v)
    n = len(s)
    return 0.5 * (s[(n - 1) // 2] + s[n // 2]) if n else float("nan")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--bin", default="build/bin", help="the tools' folder")
    p.add_argument("--dataset", default="datasets/sim_chessboard",
                   help="a make_dataset dataset with a ground_truth (its folder)")
    p.add_argument("--have", type=int, default=5, help="the dataset's views kept")
    p.add_argument("--count", type=int, default=3, help="poses added")
    p.add_argument("--seeds", type=int, default=100, help="how many seeds")
    p.add_argument("--first-seed", type=int, default=2,
                   help="the first seed (2: seed 1 is sim_chessboard's own, whose random "
                   "poses are its first views again)")
    p.add_argument("--method", default="ceres.rp1", help="the calibration scored")
    p.add_argument("--recommended", action="store_true",
                   help="also score the default calibrate run's recommended method")
    p.add_argument("--make-dataset-args", default="",
                   help="options for both renderings (the dataset's own: none for "
                   "sim_chessboard, made with make_dataset's defaults)")
    p.add_argument("--plan-args", default="",
                   help="options for plan (e.g. --pixel-sigma 0.05)")
    p.add_argument("--calibrate-args", default="",
                   help="options for every calibrate run (e.g. --intrinsics FILE)")
    p.add_argument("--plan-from-estimate", action="store_true",
                   help="plan from the cut's calibration, as for a user's data (the ground "
                   "truth hidden from plan)")
    p.add_argument("--work", default="build/bench_plan_next", help="scratch folder (replaced)")
    p.add_argument("--min-wins", type=int, default=0,
                   help="exit 1 when the plan wins fewer seeds (translation)")
    p.add_argument("--verbose", action="store_true", help="a line per seed")
    a = p.parse_args()

    for tool in ("plan", "make_dataset", "calibrate"):
        if not os.access(os.path.join(a.bin, tool), os.X_OK):
            sys.exit("bench_plan_next: no %s in --bin %s: build the tools first (cmake --build "
                     "build) or pass their folder" % (tool, a.bin))
    if not os.path.isfile(os.path.join(a.dataset, "dataset.yaml")):
        sys.exit("bench_plan_next: --dataset %s: no dataset.yaml there (give a dataset's folder)" %
                 a.dataset)
    if a.have < 1 or a.count < 1 or a.seeds < 1:
        sys.exit("bench_plan_next: --have, --count and --seeds must be at least 1")
    base = manifest(a.dataset)
    if "ground_truth" not in base:
        sys.exit("bench_plan_next: %s has no ground_truth" % a.dataset)
    if os.path.exists(a.work):
        shutil.rmtree(a.work)
    cut = os.path.join(a.work, "cut")
    write_dataset(cut, base, [(os.path.abspath(a.dataset), a.have)])
    plan_input = cut
    if a.plan_from_estimate:
        plan_input = os.path.join(a.work, "cut_without_truth")
        hidden = dict(base)
        del hidden["ground_truth"]
        write_dataset(plan_input, hidden, [(os.path.abspath(a.dataset), a.have)])
    extra = a.make_dataset_args.split()
    names = [a.method] + (["recommended"] if a.recommended else [])
    errors = {k: {n: [] for n in names} for k in ("plan", "random")}
    wins = {n: [0, 0] for n in names}
    picked = {}
    calibrate_args = a.calibrate_args.split()
    first = calibrate(a.bin, cut, a.method, a.recommended, calibrate_args)
    # The cut alone is one calibration, the same for every seed.
    errors["first"] = {n: [first[n]] for n in names}
    for s in range(a.first_seed, a.first_seed + a.seeds):
        d = os.path.join(a.work, "seed_%d" % s)
        os.makedirs(d)
        plan = os.path.join(d, "plan.txt")
        run([os.path.join(a.bin, "plan"), "--dataset", plan_input, "--next", str(a.count), "--seed",
             str(s), "--out", plan] + a.plan_args.split())
        for name, how in (("plan_views", ["--robot-poses", plan]),
                          ("random_views", ["--views", str(a.count)])):
            run([os.path.join(a.bin, "make_dataset"), "--out", os.path.join(d, name), "--seed",
                 str(s)] + how + extra)
        e = {}
        for k in ("plan", "random"):
            merged = os.path.join(d, k)
            write_dataset(merged, base, [(os.path.abspath(cut), a.have),
                                         (os.path.abspath(os.path.join(d, k + "_views")),
                                          a.count)])
            e[k] = calibrate(a.bin, merged, a.method, a.recommended, calibrate_args)
        for n in names:
            for k in ("plan", "random"):
                errors[k][n].append(e[k][n])
            wins[n][0] += e["plan"][n][0] < e["random"][n][0]
            wins[n][1] += e["plan"][n][1] < e["random"][n][1]
        if a.recommended:
            for k in ("plan", "random"):
                picked[e[k]["recommended_method"]] = picked.get(e[k]["recommended_method"], 0) + 1
        if a.verbose:
            print("  seed %3d: %s e_t %.4f (plan) %.4f (random) mm, e_R %.5f %.5f deg" %
                  (s, a.method, e["plan"][a.method][0], e["random"][a.method][0],
                   e["plan"][a.method][1], e["random"][a.method][1]))
        shutil.rmtree(d)

    last = a.first_seed + a.seeds - 1
    print("bench_plan_next: %s's first %d views + %d poses (plan --next or make_dataset's own), "
          "seeds %d-%d, make_dataset %s, calibrate %s; planned from %s%s" %
          (base["name"], a.have, a.count, a.first_seed, last, a.make_dataset_args or "(defaults)",
           a.calibrate_args or "(defaults)",
           "the cut's calibration" if a.plan_from_estimate else "the ground truth",
           ", plan " + a.plan_args if a.plan_args else ""))
    for n in names:
        print("  %s:" % n)
        print("    %-18s %12s %12s" % ("set", "e_t med, mm", "e_R med, deg"))
        for k, label in (("first", "first views only"), ("plan", "+ plan --next"),
                         ("random", "+ random")):
            print("    %-18s %12.4f %12.5f" % (label, median([v[0] for v in errors[k][n]]),
                                             median([v[1] for v in errors[k][n]])))
        print("    plan --next's X nearer the truth than random's: translation in %d of %d "
              "seeds, rotation in %d" % (wins[n][0], a.seeds, wins[n][1]))
    if picked:
        print("  recommended methods: " +
              ", ".join("%s %d" % kv for kv in sorted(picked.items(), key=lambda kv: -kv[1])))
    if wins[a.method][0] < a.min_wins:
        print("bench_plan_next: FAILED: %s: the plan won %d seeds, fewer than --min-wins %d" %
              (a.method, wins[a.method][0], a.min_wins))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
