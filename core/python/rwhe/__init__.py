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
                         methods="opencv.park,ceres.rp1", holdout=False,
                         progress=lambda stage, fraction: print(stage, fraction))
    best = out.best                       # the recommended method's dict
    best["sigma"]["X"]["translation_mm"]  # 1-sigma, mm; ["rotation_deg"] too
    best["pose"]["X"]["quaternion_xyzw"]  # and rpy_deg, translation_mm
    open("calibration.json", "w").write(out.to_json())
    rwhe.write_ros(out, "my_eye_on_hand.yaml", flavour="easy_handeye",
                   frames={"base": "base_link", "tool": "tool0",
                           "cam": "camera_color_optical_frame"})

Functions:
  methods()            the registered methods: name, formulation (AXXB/AXZB), needs_pixels, ...
  detectors()          the registered board detectors' names
  load_dataset(path)   a manifest as a dict (poses as numpy arrays, images, ground truth)
  calibrate(manifest, *, methods=None, intrinsics=None, holdout=True, folds=10,
            threads=0, keep_all_views=False, init="rwhe.shah", max_iterations=1000,
            detector="auto", report=None, accept_inconsistent=False,
            fit_board_scale=False, progress=None)
      the pipeline of tools/calibrate: board detection, the camera (Zhang's method
      unless the manifest or `intrinsics`, a camera file, gives it), PnP, the motion
      consistency checks, outlier screening, every method, the recommendation
  calibrate_poses(base_from_tool, cam_from_target, *, setup="eye_in_hand",
                  methods=None, ground_truth=None, holdout=True, folds=10, threads=0,
                  keep_all_views=False, init="rwhe.shah", max_iterations=1000,
                  report=None, accept_inconsistent=False, progress=None)
      the same from poses alone (no pixels: the reprojection methods are skipped);
      ground_truth=(X, Z) adds the errors against it (e_aR_deg, e_at_mm)
  plan(manifest, *, views=10, next=None, pixel_sigma=0.5, robot_noise="study",
       min_distance=None, max_distance=None, max_tilt_deg=None, max_roll_deg=None,
       edge_margin=None, workspace=None, seed=1, candidates=1500, length=0.0,
       out=None, pose_format="matrix4x4_rowmajor")
      the robot poses to take (tools/plan): `views` poses whose X is predicted to be
      the most certain in the dataset's scene, or with next=K the K poses to add to
      its views; a dict with base_from_tool (N, 4, 4), predicted_sigma, advice, ...
      and the pose file `out`
  write_ros(result, path, *, flavour="easy_handeye", frames=None, method=None,
            camera_link_from_optical=None, camera_frame_is_optical=False)
      the recommended (or the named) method's X as easy_handeye's NAME.yaml
      (ROS 1, ~/.ros/easy_handeye/) or easy_handeye2's NAME.calib (ROS 2,
      ~/.ros2/easy_handeye2/calibrations/), written by calibrate --ros/--ros2's
      own code; returns the static_transform_publisher and URDF lines

methods: None or "all" (every method), "study" (the study's 12), a
comma-separated string or a list of names. threads=0: all cores. folds=0:
one view left out at a time; holdout=False skips the held-out solves (the
recommendation then uses the in-sample error). report: a folder for
report.html, the self-contained page of calibrate --report (its path in
result["report"]). accept_inconsistent=True runs although the diagnosis
refuses the data (calibrate --accept-inconsistent); its finding is then in
result["warnings"]. progress: a callable(stage, fraction) called on the
calling thread as the stages advance ("detecting boards", "solving",
"held-out views", ...; fraction 0 to 1). Ctrl-C (or an exception raised by
progress) stops the call within a fraction of a second: the pipeline runs
on a worker thread, without the GIL, and checks for it between its steps.

calibrate() and calibrate_poses() return a rwhe.Result, a dict with
.best (the recommended method's dict, or None), .to_dict() (plain lists,
numbers and None: what json.dump takes) and .to_json(): dataset, setup, X_name,
Z_name, total_views, views_used, view_names (the order of every per-view
array), views (per dataset view: used or why not, its poses), dropped,
corrected, warnings, screening, camera, ground_truth, pose_advice (lines,
warnings: the pose-set advice), report (the page's path or None), recommended (method,
index into results, value, unit, rule, note) and results, one dict per
method: method, formulation, status ("ok", "failed", "skipped"), message,
X, Z (4x4 or None), metrics {"AXXB": {...}, "AXZB": {...}} (e_rR_deg,
e_rt_mm, rrmse_px, e_aR_deg, e_at_mm; NaN where undefined),
view_rrmse_px, view_error_deg and view_error_mm (each view's AX=ZB
residual), holdout, cv_rrmse_px, sigma ({"X": {"rotation_deg": [rx ry rz]
about the estimate's own axes, "translation_mm": [tx ty tz]}, "Z": ...}
1-sigma, or None), pose ({"X": {...}, "Z": {...}}: translation_mm,
quaternion_xyzw (w >= 0), rpy_deg (URDF's, R = Rz(yaw) Ry(pitch) Rx(roll)),
sigma_translation_mm, sigma_rotation_deg, sigma_rpy_deg, as calibrate's
JSON), uncertainty (source, sigma, 6x6 covariance in deg and mm, rows rx ry
rz tx ty tz), uncertainty_jacobian, setup, time_ms, iterations, termination.

Every bad argument raises rwhe.InputError (a subclass of ValueError)
naming the argument (an unknown method, init or detector name lists the
known ones; a wrong type or value says what was expected); the library's
messages name the arguments (methods=, report=, ...), not calibrate's flags.
"""

from __future__ import annotations

import json
import math
import os
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from . import _rwhe
from ._rwhe import (  # noqa: F401
    InputError,
    __version__,
    builtin_plugins_loaded,
    detectors,
    load_dataset,
    methods,
    plan,
)

__all__ = [
    "InputError",
    "Result",
    "__version__",
    "builtin_plugins_loaded",
    "calibrate",
    "calibrate_poses",
    "detectors",
    "load_dataset",
    "methods",
    "plan",
    "write_ros",
]

InputError.__module__ = "rwhe"  # shown as rwhe.InputError in tracebacks

PathLike = Union[str, "os.PathLike[str]"]
#: methods=: None or "all", "study", "a,b" or a list of names.
Methods = Union[None, str, Sequence[str]]
#: progress=: called as progress(stage, fraction), fraction from 0 to 1.
Progress = Callable[[str, float], Any]
#: A 4x4 rigid transform, or an (N, 4, 4) stack of them (metres).
Poses = npt.ArrayLike


def _plain(value: Any) -> Any:
    """value with numpy arrays as lists, numpy scalars as Python numbers and
    NaN or infinite numbers as None (strict JSON has neither)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return _plain(value.tolist())
    if isinstance(value, np.generic):
        return _plain(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


class Result(dict):  # type: ignore[type-arg]
    """What calibrate() and calibrate_poses() return: a dict (its keys in
    help(rwhe)) with the recommended method's dict as .best and a JSON form."""

    @property
    def best(self) -> Optional[Dict[str, Any]]:
        """The recommended method's dict (self["results"][index]), or None
        when no method qualified (self["recommended"]["note"] says why)."""
        index = self["recommended"]["index"]
        return None if index is None else self["results"][index]

    def to_dict(self) -> Dict[str, Any]:
        """The result as plain lists, numbers, strings and None (NaN, which
        marks a metric that is undefined, becomes None): json.dump takes it."""
        return _plain(dict(self))

    def to_json(self, **kwargs: Any) -> str:
        """The result as JSON text (strict: no NaN); kwargs go to json.dumps
        (e.g. indent=2)."""
        return json.dumps(self.to_dict(), allow_nan=False, **kwargs)


def calibrate(
    manifest: PathLike,
    *,
    methods: Methods = None,
    intrinsics: Optional[PathLike] = None,
    holdout: bool = True,
    folds: int = 10,
    threads: int = 0,
    keep_all_views: bool = False,
    init: str = "rwhe.shah",
    max_iterations: int = 1000,
    detector: str = "auto",
    report: Optional[PathLike] = None,
    accept_inconsistent: bool = False,
    fit_board_scale: bool = False,
    progress: Optional[Progress] = None,
) -> Result:
    # Every parameter, by name, to the extension (the stub _rwhe.pyi has
    # the same signature; tests/python/test_package.py checks they agree).
    return Result(_rwhe.calibrate(**locals()))


calibrate.__doc__ = _rwhe.calibrate.__doc__.split("\n", 1)[1].strip()


def calibrate_poses(
    base_from_tool: Poses,
    cam_from_target: Poses,
    *,
    setup: str = "eye_in_hand",
    methods: Methods = None,
    ground_truth: Optional[Tuple[Poses, Poses]] = None,
    holdout: bool = True,
    folds: int = 10,
    threads: int = 0,
    keep_all_views: bool = False,
    init: str = "rwhe.shah",
    max_iterations: int = 1000,
    report: Optional[PathLike] = None,
    accept_inconsistent: bool = False,
    progress: Optional[Progress] = None,
) -> Result:
    return Result(_rwhe.calibrate_poses(**locals()))  # as calibrate()


calibrate_poses.__doc__ = _rwhe.calibrate_poses.__doc__.split("\n", 1)[1].strip()


_FRAME_KEYS = ("base", "tool", "cam", "target")


def _frames_spec(frames: Union[None, str, Mapping[str, str]]) -> str:
    if frames is None:
        return ""
    if isinstance(frames, str):
        return frames
    if not isinstance(frames, Mapping):
        raise InputError(
            "frames: expected a dict such as {'base': 'base_link', 'tool': 'tool0', "
            "'cam': 'camera_color_optical_frame'} or a string 'base=...,tool=...', got "
            + type(frames).__name__
        )
    parts = []
    for key, name in frames.items():
        if key not in _FRAME_KEYS:
            raise InputError(
                f"frames: unknown frame {key!r}: give 'base', 'tool', 'cam' and 'target'"
            )
        if not isinstance(name, str) or "," in name or "=" in name:
            raise InputError(f"frames[{key!r}]: expected a ROS frame name (a str), got {name!r}")
        parts.append(f"{key}={name}")
    return ",".join(parts)


def _chosen(result: Mapping[str, Any], method: Optional[str]) -> Mapping[str, Any]:
    """The method's dict write_ros exports: result itself when it is one
    method's dict, else the named or the recommended one of result["results"]."""
    if not isinstance(result, Mapping):
        raise InputError(
            "result: expected what rwhe.calibrate() or calibrate_poses() returned, or one "
            "of its result['results'], got " + type(result).__name__
        )
    if "results" not in result:
        if "X" not in result or "setup" not in result:
            raise InputError("result: has neither 'results' nor a method's 'X' and 'setup'")
        if method is not None and result.get("method") != method:
            raise InputError(f"method: {method!r}, but result is {result.get('method')!r}'s")
        return result
    if method is None:
        rec = result["recommended"]
        if rec["index"] is None:
            raise InputError(
                f"result: no method is recommended ({rec['note']}); choose one with method=NAME"
            )
        return result["results"][rec["index"]]
    for r in result["results"]:
        if r["method"] == method:
            return r
    raise InputError(
        f"method: {method!r} did not run (left out of methods='all'?); name it in methods="
    )


def write_ros(
    result: Mapping[str, Any],
    path: PathLike,
    *,
    flavour: str = "easy_handeye",
    frames: Union[None, str, Mapping[str, str]] = None,
    method: Optional[str] = None,
    camera_link_from_optical: Optional[str] = None,
    camera_frame_is_optical: bool = False,
) -> str:
    """Writes a method's X as a ROS hand-eye calibration file, as calibrate
    --ros / --ros2 does (the same C++ writers), and returns the
    static_transform_publisher lines (ROS 1, ROS 2) and the URDF joint for
    X (and Z).

    result: what calibrate() or calibrate_poses() returned (its recommended
    method, or `method`), or one of its result["results"].
    flavour: "easy_handeye" (ROS 1: path NAME.yaml, with parameters:
    {namespace, eye_on_hand, the four frames} and transformation:, the
    layout easy_handeye has loaded since v0.3.0; its publish.launch reads
    ~/.ros/easy_handeye/NAME.yaml) or "easy_handeye2" (ROS 2: path
    NAME.calib, loaded from ~/.ros2/easy_handeye2/calibrations/). NAME, the
    calibration's name, is the file's name: letters, digits and '_'.
    frames: the ROS frame names, {"base": ..., "tool": ..., "cam": ...,
    "target": ...} or "base=...,tool=...", defaults base_link, tool0,
    camera_optical_frame, calib_target. X ends in the camera's optical
    frame; a cam name without "optical" is refused unless
    camera_frame_is_optical=True, or camera_link_from_optical="rep103" (or
    "x,y,z,qx,qy,qz,qw", tf2_echo LINK OPTICAL's transform) publishes X to
    that body frame (camera_link) instead.
    Raises rwhe.InputError naming the argument."""
    chosen = _chosen(result, method)
    if chosen.get("status") != "ok" or chosen.get("X") is None:
        raise InputError(
            f"result: {chosen.get('method')} gave no result ({chosen.get('message', '')}); "
            "choose another with method=NAME"
        )
    if not isinstance(flavour, str):
        raise InputError("flavour: expected 'easy_handeye' or 'easy_handeye2', got "
                         + type(flavour).__name__)
    if camera_link_from_optical is not None and not isinstance(camera_link_from_optical, str):
        raise InputError("camera_link_from_optical: expected 'rep103' or 'x,y,z,qx,qy,qz,qw'")
    return _rwhe._write_ros(
        chosen["X"],
        chosen.get("Z"),
        chosen["setup"],
        path,
        flavour,
        _frames_spec(frames),
        str(chosen.get("method", "")),
        camera_link_from_optical or "",
        camera_frame_is_optical,
    )
