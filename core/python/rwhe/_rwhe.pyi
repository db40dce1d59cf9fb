# Types of the extension rwhe._rwhe (core/python/rwhe_module.cc and py_*.cc), whose
# functions take Python objects and check them themselves (raising
# InputError naming the argument); the package rwhe wraps them with the same
# parameters (rwhe/__init__.py). tests/python checks that this stub and the
# module agree: the same functions, parameters, keyword-only markers and
# defaults.
import os
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

import numpy.typing as npt

_Path = Union[str, os.PathLike[str]]
_Methods = Union[None, str, Sequence[str]]
_Progress = Callable[[str, float], Any]

class InputError(ValueError): ...

__version__: str

def _python_words(text: str, manifest_arg: str) -> str: ...
def _write_ros(
    X: npt.ArrayLike,
    Z: Optional[npt.ArrayLike],
    setup: str,
    path: _Path,
    flavour: str,
    frames: str,
    method: str,
    camera_link_from_optical: str,
    camera_frame_is_optical: bool,
) -> str: ...
def builtin_plugins_loaded() -> bool: ...
def methods() -> List[Dict[str, Any]]: ...
def detectors() -> List[str]: ...
def load_dataset(path: _Path) -> Dict[str, Any]: ...
def calibrate(
    manifest: _Path,
    *,
    methods: _Methods = None,
    intrinsics: Optional[_Path] = None,
    holdout: bool = True,
    folds: int = 10,
    threads: int = 0,
    keep_all_views: bool = False,
    init: str = "rwhe.shah",
    max_iterations: int = 1000,
    detector: str = "auto",
    report: Optional[_Path] = None,
    accept_inconsistent: bool = False,
    fit_board_scale: bool = False,
    progress: Optional[_Progress] = None,
) -> Dict[str, Any]: ...
def calibrate_poses(
    base_from_tool: npt.ArrayLike,
    cam_from_target: npt.ArrayLike,
    *,
    setup: str = "eye_in_hand",
    methods: _Methods = None,
    ground_truth: Optional[Tuple[npt.ArrayLike, npt.ArrayLike]] = None,
    holdout: bool = True,
    folds: int = 10,
    threads: int = 0,
    keep_all_views: bool = False,
    init: str = "rwhe.shah",
    max_iterations: int = 1000,
    report: Optional[_Path] = None,
    accept_inconsistent: bool = False,
    progress: Optional[_Progress] = None,
) -> Dict[str, Any]: ...
def plan(
    manifest: _Path,
    *,
    views: int = 10,
    next: Optional[int] = None,
    pixel_sigma: float = 0.5,
    robot_noise: str = "study",
    min_distance: Optional[float] = None,
    max_distance: Optional[float] = None,
    max_tilt_deg: Optional[float] = None,
    max_roll_deg: Optional[float] = None,
    edge_margin: Optional[float] = None,
    workspace: Optional[Sequence[float]] = None,
    seed: int = 1,
    candidates: int = 1500,
    length: float = 0.0,
    out: Optional[_Path] = None,
    pose_format: str = "matrix4x4_rowmajor",
) -> Dict[str, Any]: ...
