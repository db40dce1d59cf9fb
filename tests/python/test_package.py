"""pytest suite of the package's Python side (issue 24): the version and
metadata, the types (_rwhe.pyi against the module), labelled error bars,
quaternion and rpy, to_json, write_ros read back by easy_handeye's and
easy_handeye2's loaders, progress and Ctrl-C.

ctest runs it with the build tree's module on PYTHONPATH (tests/CMakeLists.txt):
    PYTHONPATH=build/python /usr/bin/python3 -m pytest tests/python/test_package.py
"""

import ast
import importlib.metadata
import inspect
import json
import math
import os
import pathlib
import re
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import pytest

import rwhe
from rwhe import _rwhe

SOURCE_DIR = pathlib.Path(__file__).resolve().parents[1].parent
SIM_CHESSBOARD = SOURCE_DIR / "datasets" / "sim_chessboard" / "dataset.yaml"
# The shared datasets beside the checkout (../shared, as the other tests find them).
KUKA_1 = SOURCE_DIR.parent / "shared" / "datasets" / "kuka_1" / "dataset.yaml"

sys.path.insert(0, str(SOURCE_DIR / "tests" / "ros"))
from pose_math import quaternion_matrix, rigid, rotation, rpy_rotation  # noqa: E402


def noisy_scene(seed=5, views=15, setup="eye_in_hand"):
    """Poses of a known X and Z with 0.1 mm / 0.06 deg camera-pose noise."""
    rng = np.random.default_rng(seed)
    X = rigid(rotation(rng), [0.05, -0.03, 0.09])
    Z = rigid(rotation(rng), [0.8, 0.1, 0.05])
    A = np.array([rigid(rotation(rng), rng.uniform(-0.5, 0.5, 3)) for _ in range(views)])
    if setup == "eye_in_hand":  # A X B = Z
        B = [np.linalg.inv(X) @ np.linalg.inv(a) @ Z for a in A]
    else:  # X = base_from_cam, Z = tool_from_target: B = X^-1 A Z
        B = [np.linalg.inv(X) @ a @ Z for a in A]
    B = np.array([rigid(b[:3, :3] @ rotation(rng, 0, 1e-3), b[:3, 3] + rng.normal(0, 1e-4, 3))
                  for b in B])
    return A, B, X, Z


def rpy_matrix(rpy_deg):
    return rpy_rotation(np.radians(rpy_deg))


# --- version and metadata ---------------------------------------------------

def cmake_version():
    text = (SOURCE_DIR / "CMakeLists.txt").read_text()
    return re.search(r"project\(rwhe VERSION ([0-9.]+)", text).group(1)


def test_version_is_the_cmake_projects_and_the_wheels():
    assert rwhe.__version__ == cmake_version()
    # pyproject.toml's version is read from CMakeLists.txt by its regex.
    pyproject = (SOURCE_DIR / "pyproject.toml").read_text()
    regex = re.search(r"^regex = '(.*)'$", pyproject, re.M).group(1)
    assert re.search(regex, (SOURCE_DIR / "CMakeLists.txt").read_text()).group("value") == \
        rwhe.__version__
    try:
        installed = importlib.metadata.version("rwhe")
    except importlib.metadata.PackageNotFoundError:
        installed = None  # the build tree's module has no metadata (test_pip_install has)
    if installed is not None and pathlib.Path(rwhe.__file__).parent.name == "rwhe" and \
            "site-packages" in rwhe.__file__:
        assert installed == rwhe.__version__


# --- types ------------------------------------------------------------------

def stub_functions():
    path = pathlib.Path(_rwhe.__file__).with_name("_rwhe.pyi")
    assert path.exists(), f"{path}: the stub is not beside the extension"
    assert pathlib.Path(_rwhe.__file__).with_name("py.typed").exists()
    tree = ast.parse(path.read_text())
    return {node.name: node for node in tree.body if isinstance(node, ast.FunctionDef)}


def stub_parameters(node):
    """[(name, kind, default or None, annotation text)] of a stub's def."""
    a = node.args
    out = []
    positional = a.posonlyargs + a.args
    defaults = [None] * (len(positional) - len(a.defaults)) + list(a.defaults)
    for arg, d in zip(positional, defaults):
        out.append((arg.arg, "positional", None if d is None else ast.literal_eval(d),
                    ast.unparse(arg.annotation) if arg.annotation else None))
    for arg, d in zip(a.kwonlyargs, a.kw_defaults):
        out.append((arg.arg, "keyword", None if d is None else ast.literal_eval(d),
                    ast.unparse(arg.annotation) if arg.annotation else None))
    return out


def module_parameters(function):
    """[(name, kind, default)] from pybind11's signature line in __doc__."""
    line = function.__doc__.splitlines()[0]
    inner = line[line.index("(") + 1:line.rindex(") ->")]
    out, kind = [], "positional"
    for part in re.split(r",\s*(?![^\[]*\])", inner) if inner else []:
        if part == "*":
            kind = "keyword"
            continue
        m = re.fullmatch(r"(\w+): [^=]+?(?: = (.*))?", part)
        default = m.group(2)
        value = None if default in (None, "None") else ast.literal_eval(default)
        out.append((m.group(1), kind, value))
    return out


def test_stub_matches_the_module():
    stubs = stub_functions()
    functions = {n for n, f in vars(_rwhe).items() if callable(f) and not isinstance(f, type)}
    assert functions == set(stubs), "functions in the module but not the stub, or the reverse"
    for name, node in stubs.items():
        from_stub = [p[:3] for p in stub_parameters(node)]
        assert from_stub == module_parameters(getattr(_rwhe, name)), name
        for pname, _, _, annotation in stub_parameters(node):
            assert annotation not in (None, "object", "Any"), f"{name}({pname}) is untyped"
        assert node.returns is not None, name


def test_public_functions_have_typed_signatures_matching_the_stub():
    stubs = stub_functions()
    for name in ("calibrate", "calibrate_poses"):
        sig = inspect.signature(getattr(rwhe, name))
        params = [(p.name, "keyword" if p.kind is p.KEYWORD_ONLY else "positional",
                   None if p.default is p.empty else p.default) for p in sig.parameters.values()]
        assert params == [p[:3] for p in stub_parameters(stubs[name])], name
        for p in sig.parameters.values():
            assert p.annotation is not p.empty and p.annotation not in ("object", "Any"), p
        assert sig.return_annotation == "Result"
        assert "Calibrates" in getattr(rwhe, name).__doc__
    sig = inspect.signature(rwhe.write_ros)
    assert list(sig.parameters)[:2] == ["result", "path"]
    assert sig.parameters["flavour"].default == "easy_handeye"
    assert all(p.annotation is not p.empty for p in sig.parameters.values())


# --- results ----------------------------------------------------------------

def test_sigma_is_labelled_and_matches_the_covariance():
    A, B, X, Z = noisy_scene()
    out = rwhe.calibrate_poses(A, B, methods=["ceres.zc2_block", "rwhe.li"], holdout=True,
                               threads=2)
    for r in out["results"]:
        assert r["status"] == "ok", r["message"]
        for key in ("X", "Z"):
            sigma = r["sigma"][key]
            assert set(sigma) == {"rotation_deg", "translation_mm"}
            cov = r["uncertainty"]["covariance"][key]
            assert np.allclose(sigma["rotation_deg"], np.sqrt(np.diag(cov)[:3]), rtol=1e-12)
            assert np.allclose(sigma["translation_mm"], np.sqrt(np.diag(cov)[3:]), rtol=1e-12)
            # 0.1 mm of camera-pose noise over 15 views: tenths of a mm, hundredths of a deg.
            assert 0.005 < sigma["translation_mm"].max() < 1.0, sigma
            assert 1e-4 < sigma["rotation_deg"].max() < 0.5, sigma
            assert r["pose"][key]["sigma_translation_mm"].tolist() == \
                sigma["translation_mm"].tolist()


def test_pose_has_quaternion_and_rpy_of_the_matrix():
    A, B, X, Z = noisy_scene(seed=8)
    out = rwhe.calibrate_poses(A, B, methods=["rwhe.li"], holdout=False)
    r = out.best
    assert r is out["results"][0]
    for key in ("X", "Z"):
        pose, m = r["pose"][key], r[key]
        q = pose["quaternion_xyzw"]
        assert abs(np.linalg.norm(q) - 1) < 1e-12 and q[3] >= 0
        assert np.abs(quaternion_matrix(q) - m[:3, :3]).max() < 1e-12
        assert np.abs(rpy_matrix(pose["rpy_deg"]) - m[:3, :3]).max() < 1e-12
        assert np.abs(pose["translation_mm"] - 1e3 * m[:3, 3]).max() < 1e-9
        assert pose["sigma_rotation_deg"] is None  # no holdout: rwhe.li has no error bars


def test_to_json_round_trip():
    A, B, X, Z = noisy_scene(seed=2)
    out = rwhe.calibrate_poses(A, B, methods=["ceres.zc2_block", "rwhe.li"], holdout=True,
                               ground_truth=(X, Z))
    assert isinstance(out, rwhe.Result) and isinstance(out, dict)
    with pytest.raises(TypeError):
        json.dumps(out)  # numpy arrays: hence to_json
    text = out.to_json(indent=1)
    back = json.loads(text)
    assert back == out.to_dict()
    assert "NaN" not in text
    for r, b in zip(out["results"], back["results"]):
        assert b["method"] == r["method"]
        assert np.array_equal(np.array(b["X"]), r["X"])  # exact: repr of a float round-trips
        assert np.array_equal(np.array(b["pose"]["X"]["quaternion_xyzw"]),
                              r["pose"]["X"]["quaternion_xyzw"])
        assert b["sigma"]["X"]["translation_mm"] == r["sigma"]["X"]["translation_mm"].tolist()
        for k, v in r["metrics"]["AXXB"].items():  # NaN (undefined) as null
            assert b["metrics"]["AXXB"][k] == (None if isinstance(v, float) and math.isnan(v)
                                               else v)
    assert back["recommended"]["method"] == out["recommended"]["method"]
    assert np.array_equal(np.array(back["views"][3]["base_from_tool"]),
                          out["views"][3]["base_from_tool"])


# --- write_ros ---------------------------------------------------------------

@pytest.mark.parametrize("setup", ["eye_in_hand", "eye_to_hand"])
def test_write_ros_files_load_in_easy_handeye_and_easy_handeye2(tmp_path, setup):
    loaders = pytest.importorskip("easy_handeye_loaders")
    A, B, X, Z = noisy_scene(seed=4, setup=setup)
    out = rwhe.calibrate_poses(A, B, setup=setup, methods=["rwhe.li", "ceres.zc2_block"],
                               holdout=False)
    frames = {"base": "base_link", "tool": "flange", "cam": "camera_color_optical_frame",
              "target": "board"}
    lines = rwhe.write_ros(out, tmp_path / "lab_cell.yaml", frames=frames)
    rwhe.write_ros(out, tmp_path / "lab_cell.calib", flavour="easy_handeye2", frames=frames)
    best = out.best
    parent = "flange" if setup == "eye_in_hand" else "base_link"
    assert f"{parent} camera_color_optical_frame" in lines  # ROS 1's positional line
    assert "static_transform_publisher" in lines and "<joint" in lines
    for loaded in (loaders.load_easy_handeye(tmp_path / "lab_cell.yaml"),
                   loaders.load_easy_handeye2(tmp_path / "lab_cell.calib")):
        assert loaded["parent"] == parent and loaded["child"] == "camera_color_optical_frame"
        m = np.eye(4)
        m[:3, :3] = quaternion_matrix(loaded["rotation"])
        m[:3, 3] = loaded["translation"]
        assert np.abs(m - best["X"]).max() < 1e-12
    params = loaders.load_easy_handeye(tmp_path / "lab_cell.yaml")["parameters"]
    assert params["namespace"] == "/lab_cell/"
    assert params["eye_on_hand"] == (setup == "eye_in_hand")
    # One method's dict, by name; a camera_link through REP 103.
    rwhe.write_ros(out, tmp_path / "link.calib", flavour="easy_handeye2", method="rwhe.li",
                   frames="cam=camera_link", camera_link_from_optical="rep103")
    link = loaders.load_easy_handeye2(tmp_path / "link.calib")
    assert link["child"] == "camera_link"
    li = {r["method"]: r for r in out["results"]}["rwhe.li"]
    assert np.allclose(link["translation"], li["X"][:3, 3], atol=1e-12)  # REP 103: same origin
    rwhe.write_ros(li, tmp_path / "one.yaml")
    assert loaders.load_easy_handeye(tmp_path / "one.yaml")["child"] == "camera_optical_frame"


def test_write_ros_refuses_in_the_arguments_words(tmp_path):
    A, B, X, Z = noisy_scene(seed=4)
    out = rwhe.calibrate_poses(A, B, methods=["rwhe.li"], holdout=False)
    with pytest.raises(rwhe.InputError, match=r"frames="):
        rwhe.write_ros(out, tmp_path / "a.yaml", frames={"cam": "camera_link"})
    with pytest.raises(rwhe.InputError, match="flavour"):
        rwhe.write_ros(out, tmp_path / "a.yaml", flavour="moveit")
    with pytest.raises(rwhe.InputError, match=r"\.calib"):
        rwhe.write_ros(out, tmp_path / "a.yaml", flavour="easy_handeye2")
    with pytest.raises(rwhe.InputError, match="ROS name"):
        rwhe.write_ros(out, tmp_path / "my-cell.yaml")
    with pytest.raises(rwhe.InputError, match="did not run"):
        rwhe.write_ros(out, tmp_path / "a.yaml", method="ceres.rp1")
    with pytest.raises(rwhe.InputError, match="unknown frame"):
        rwhe.write_ros(out, tmp_path / "a.yaml", frames={"camera": "x_optical"})
    assert not list(tmp_path.iterdir())


# --- progress and Ctrl-C ------------------------------------------------------

def test_progress_is_called_on_the_calling_thread():
    calls = []
    out = rwhe.calibrate(SIM_CHESSBOARD, methods=["opencv.park", "ceres.rp1"], folds=3,
                         progress=lambda stage, f: calls.append((stage, f, threading.get_ident())))
    assert out.best is not None
    stages = [c[0] for c in calls]
    for stage in ("detecting boards", "calibrating the camera", "solving", "held-out views"):
        assert stage in stages, stages
    assert {c[2] for c in calls} == {threading.get_ident()}
    assert all(isinstance(f, float) and 0.0 <= f <= 1.0 for _, f, _ in calls)
    detecting = [f for s, f, _ in calls if s == "detecting boards"]
    assert detecting[0] == 0.0 and detecting[-1] == 1.0 and detecting == sorted(detecting)
    assert len(detecting) == 13  # 0 and each of the 12 images
    assert calls[-1][:2] == ("held-out views", 1.0)


def test_progress_exception_stops_the_call():
    class Stop(Exception):
        pass

    def progress(stage, fraction):
        if stage == "solving":
            raise Stop(stage)

    A, B, X, Z = noisy_scene(seed=3)
    with pytest.raises(Stop):
        rwhe.calibrate_poses(A, B, methods=["rwhe.li"], progress=progress)
    with pytest.raises(rwhe.InputError, match="progress: expected a callable"):
        rwhe.calibrate_poses(A, B, methods=["rwhe.li"], progress="yes")
    # The module still works after a stopped call.
    assert rwhe.calibrate_poses(A, B, methods=["rwhe.li"]).best["status"] == "ok"


# The child reports on stderr: visp.handeye's solver sends stdout to
# /dev/null while ViSP runs (visp_solver.cc, ScopedStdoutSilencer).
CTRL_C_CHILD = textwrap.dedent("""
    import sys, rwhe
    def progress(stage, fraction):
        print("stage", stage, fraction, file=sys.stderr, flush=True)
    try:
        rwhe.calibrate(sys.argv[1], progress=progress)
        print("finished", file=sys.stderr, flush=True)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr, flush=True)
""")


@pytest.mark.parametrize("stage", ["detecting boards", "solving", "held-out views"])
def test_ctrl_c_stops_a_kuka_1_call_within_half_a_second(stage):
    if not KUKA_1.exists():
        message = f"{KUKA_1} is absent: the shared datasets are not beside the checkout"
        if os.environ.get("RWHE_REQUIRE_SHARED") == "1":  # CI (.ci/run)
            pytest.fail(message)
        pytest.skip(message)
    child = subprocess.Popen([sys.executable, "-c", CTRL_C_CHILD, str(KUKA_1)],
                             stderr=subprocess.PIPE, text=True, env=dict(os.environ))
    try:
        seen = []
        for line in child.stderr:
            seen.append(line.strip())
            # At the stage's start (detection: after its first image).
            if line.startswith(f"stage {stage} "):
                if stage != "detecting boards" or float(line.split()[-1]) > 0:
                    break
        else:
            pytest.fail(f"the call never reached {stage!r}: {seen[-5:]}")
        time.sleep(0.05)
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        rest = []
        for line in child.stderr:
            rest.append(line.strip())
            if line.strip() in ("interrupted", "finished"):
                break
        latency = time.monotonic() - sent
        assert rest and rest[-1] == "interrupted", rest[-5:]
        print(f"Ctrl-C in {stage!r}: KeyboardInterrupt after {1e3 * latency:.0f} ms "
              f"(load {os.getloadavg()[0]:.1f})")
        assert latency < 0.5, f"{1e3 * latency:.0f} ms"
        assert child.wait(timeout=30) == 0
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
