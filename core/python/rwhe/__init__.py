"""rwhe: robot-world / hand-eye calibration.

Finds X = tool_from_cam (where the camera sits on the tool) and
Z = base_from_target (where the board sits in the robot's base) from robot
poses and board images. Frames are named a_from_b (x_in_a = a_from_b @ x_in_b),
in metres and radians; a pose is a 4x4 numpy array, a list of poses an
(N, 4, 4) array.

Eye-to-hand (setup="eye_to_hand": the camera fixed, the board on the tool):
X = base_from_cam and Z = tool_from_target. Each result also carries X and Z
under these names (result["tool_from_cam"] or result["base_from_cam"], ...).

    import numpy as np, rwhe
    out = rwhe.calibrate_poses(base_from_tool, cam_from_target,   # (N, 4, 4) each
                               methods=["opencv.park", "rwhe.li"])
    best = out["results"][out["recommended"]["index"]]
    X, Z = best["X"], best["Z"]

    out = rwhe.calibrate("datasets/sim_chessboard/dataset.yaml",
                         methods="opencv.park,ceres.rp1", holdout=False)

Functions:
  methods()            the registered methods: name, formulation (AXXB/AXZB), needs_pixels, ...
  detectors()          the registered board detectors' names
  load_dataset(path)   a manifest as a dict (poses as numpy arrays, images, ground truth)
  calibrate(manifest, *, methods=None, intrinsics=None, holdout=True, folds=10,
            threads=0, keep_all_views=False, init="rwhe.shah", max_iterations=1000,
            detector="auto", report=None, accept_inconsistent=False,
            fit_board_scale=False)
      the pipeline of tools/calibrate: board detection, the camera (Zhang's method
      unless the manifest or `intrinsics`, a camera file, gives it), PnP, the motion
      consistency checks, outlier screening, every method, the recommendation
  calibrate_poses(base_from_tool, cam_from_target, *, setup="eye_in_hand",
                  methods=None, ground_truth=None, holdout=True, folds=10, threads=0,
                  keep_all_views=False, init="rwhe.shah", max_iterations=1000,
                  report=None, accept_inconsistent=False)
      the same from poses alone (no pixels: the reprojection methods are skipped);
      ground_truth=(X, Z) adds the errors against it (e_aR_deg, e_at_mm)

methods: None or "all" (every method), "study" (the study's 12), a
comma-separated string or a list of names. threads=0: all cores. folds=0:
one view left out at a time; holdout=False skips the held-out solves (the
recommendation then uses the in-sample error). report: a folder for
report.html, the self-contained page of calibrate --report (its path in
result["report"]). accept_inconsistent=True runs although the diagnosis
refuses the data (calibrate --accept-inconsistent); its finding is then in
result["warnings"].

calibrate() and calibrate_poses() return a dict: dataset, setup, X_name,
Z_name, total_views, views_used, view_names (the order of every per-view
array), views (per dataset view: used or why not, its poses), dropped,
corrected, warnings, screening, camera, ground_truth, pose_advice (lines,
warnings: the pose-set advice), report (the page's path or None), recommended (method,
index into results, value, unit, rule, note) and results, one dict per
method: method, formulation, status ("ok", "failed", "skipped"), message,
X, Z (4x4 or None), metrics {"AXXB": {...}, "AXZB": {...}} (e_rR_deg,
e_rt_mm, rrmse_px, e_aR_deg, e_at_mm; NaN where undefined),
view_rrmse_px, view_error_deg and view_error_mm (each view's AX=ZB
residual), holdout, cv_rrmse_px, sigma ({"X": [rx ry rz deg, tx ty tz mm],
"Z": ...} 1-sigma, or None), uncertainty (source, sigma, 6x6 covariance in
deg and mm), uncertainty_jacobian, time_ms, iterations, termination.

Every bad argument raises rwhe.InputError (a subclass of ValueError)
naming the argument (an unknown method, init or detector name lists the
known ones; a wrong type or value says what was expected); the library's
messages name the arguments (methods=, report=, ...), not calibrate's flags.
"""

from ._rwhe import (  # noqa: F401
    InputError,
    __version__,
    builtin_plugins_loaded,
    calibrate,
    calibrate_poses,
    detectors,
    load_dataset,
    methods,
)

__all__ = [
    "InputError",
    "__version__",
    "builtin_plugins_loaded",
    "calibrate",
    "calibrate_poses",
    "detectors",
    "load_dataset",
    "methods",
]

InputError.__module__ = "rwhe"  # shown as rwhe.InputError in tracebacks
