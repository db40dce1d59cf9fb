"""pytest suite of the Python module rwhe (core/python).

ctest runs it with the build tree's module on PYTHONPATH (tests/CMakeLists.txt):
    PYTHONPATH=build/python /usr/bin/python3 -m pytest tests/python
"""

import os
import pathlib
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import rwhe
from pose_math import rigid, rotation

SOURCE_DIR = pathlib.Path(__file__).resolve().parents[2]
SIM_CHESSBOARD = SOURCE_DIR / "datasets" / "sim_chessboard" / "dataset.yaml"


def random_rigid(rng, scale=0.5):
    return rigid(rotation(rng), rng.uniform(-scale, scale, 3))


def eye_in_hand_scene(rng, views=10):
    """Exact poses of a known X = tool_from_cam and Z = base_from_target:
    A_i X B_i = Z with A_i = base_from_tool_i, B_i = cam_from_target_i."""
    tool_from_cam = rigid(rotation(rng), [0.05, -0.03, 0.09])
    base_from_target = rigid(rotation(rng), [0.8, 0.1, 0.05])
    base_from_tool = np.array([random_rigid(rng) for _ in range(views)])
    cam_from_target = np.array(
        [np.linalg.inv(tool_from_cam) @ np.linalg.inv(a) @ base_from_target for a in base_from_tool]
    )
    return base_from_tool, cam_from_target, tool_from_cam, base_from_target


def by_method(result):
    return {r["method"]: r for r in result["results"]}


def max_gap(a, b):
    return float(np.abs(np.asarray(a) - np.asarray(b)).max())


def rotation_deg(a, b):
    c = (np.trace(a[:3, :3].T @ b[:3, :3]) - 1) / 2
    return float(np.degrees(np.arccos(np.clip(c, -1, 1))))


# --- import, version, registries -------------------------------------------


def test_import_and_version():
    assert isinstance(rwhe.__version__, str)
    assert rwhe.__version__.count(".") == 2
    assert all(p.isdigit() for p in rwhe.__version__.split("."))
    assert rwhe.builtin_plugins_loaded()
    assert issubclass(rwhe.InputError, ValueError)
    assert rwhe.calibrate.__doc__ and rwhe.__doc__


def test_methods_list_every_builtin_solver():
    methods = {m["name"]: m for m in rwhe.methods()}
    assert len(methods) >= 20
    for name in ("opencv.park", "opencv.tsai", "opencv.li", "visp.handeye", "rwhe.shah",
                 "rwhe.li", "ceres.rp1", "ceres.rx"):
        assert name in methods, name
    assert methods["opencv.park"]["formulation"] == "AXXB"
    assert methods["opencv.park"]["needs_pixels"] is False
    assert methods["rwhe.li"]["formulation"] == "AXZB"
    assert methods["ceres.rp1"]["formulation"] == "AXZB"
    assert methods["ceres.rp1"]["needs_pixels"] is True
    assert methods["ceres.rp1"]["needs_initial_guess"] is True
    assert {m["formulation"] for m in methods.values()} == {"AXXB", "AXZB"}


def test_methods_match_the_calibrate_tool():
    """The module registers exactly the solvers calibrate --list-methods shows."""
    calibrate = os.environ.get("RWHE_CALIBRATE", "")
    if not os.path.isfile(calibrate):
        pytest.skip("RWHE_CALIBRATE (the calibrate tool) not given")
    listing = subprocess.run([calibrate, "--list-methods"], check=True, capture_output=True,
                             text=True).stdout
    tool = {line.split()[0]: line.split()[1] for line in listing.splitlines() if line.strip()}
    assert tool == {m["name"]: m["formulation"] for m in rwhe.methods()}


def test_detectors_list_every_builtin_detector():
    assert {"chessboard", "charuco", "apriltag"} <= set(rwhe.detectors())


# --- datasets ---------------------------------------------------------------


def test_load_dataset_manifest():
    d = rwhe.load_dataset(SIM_CHESSBOARD)
    assert d["name"] == "sim_chessboard"
    assert d["setup"] == "eye_in_hand"
    assert d["X_name"] == "tool_from_cam" and d["Z_name"] == "base_from_target"
    assert d["num_views"] == 12
    assert d["base_from_tool"].shape == (12, 4, 4)
    np.testing.assert_allclose(d["base_from_tool"][:, 3, :], np.tile([0, 0, 0, 1], (12, 1)))
    assert d["cam_from_target"] is None  # an image dataset
    assert len(d["image_files"]) == 12 and all(os.path.isfile(f) for f in d["image_files"])
    assert d["image_size"] == (1024, 768)
    assert d["board"]["type"] == "chessboard" and (d["board"]["cols"], d["board"]["rows"]) == (9, 6)
    truth = d["ground_truth"]
    assert truth["X"].shape == (4, 4)
    np.testing.assert_allclose(truth["X"][:3, 3], [0.05, -0.03, 0.09])
    np.testing.assert_allclose(truth["tool_from_cam"], truth["X"])
    np.testing.assert_allclose(truth["base_from_target"][:3, 3], [0.8, 0.1, 0.05])
    # A folder holding dataset.yaml reads the same.
    assert rwhe.load_dataset(str(SIM_CHESSBOARD.parent))["num_views"] == 12


# --- pose-only calibration --------------------------------------------------


def test_pose_only_recovers_x_and_z():
    base_from_tool, cam_from_target, X, Z = eye_in_hand_scene(np.random.default_rng(7))
    methods = ["opencv.park", "rwhe.li", "opencv.shah", "ceres.zc2_block", "ceres.rp1"]
    out = rwhe.calibrate_poses(base_from_tool, cam_from_target, methods=methods,
                               ground_truth=(X, Z))
    assert out["setup"] == "eye_in_hand" and out["X_name"] == "tool_from_cam"
    assert out["views_used"] == 10 and out["total_views"] == 10
    assert out["camera"] is None
    results = by_method(out)
    assert list(results) == methods
    for name in ("opencv.park", "rwhe.li", "opencv.shah", "ceres.zc2_block"):
        r = results[name]
        assert r["status"] == "ok", r["message"]
        assert r["X"].shape == (4, 4) and r["Z"].shape == (4, 4)
        assert max_gap(r["X"], X) < 1e-6, name
        assert max_gap(r["Z"], Z) < 1e-6, name
        np.testing.assert_allclose(r["tool_from_cam"], r["X"])
        np.testing.assert_allclose(r["base_from_target"], r["Z"])
        assert r["metrics"]["AXZB"]["e_at_mm"] < 1e-6  # against ground_truth
        assert r["metrics"]["AXZB"]["e_rt_mm"] < 1e-6
        assert r["view_error_mm"].shape == (10,) and r["view_error_mm"].max() < 1e-6
        assert np.isnan(r["metrics"]["AXZB"]["rrmse_px"])  # no pixels
    assert results["opencv.park"]["formulation"] == "AXXB"
    assert results["rwhe.li"]["formulation"] == "AXZB"
    assert results["rwhe.li"]["Z_estimated"] and not results["opencv.park"]["Z_estimated"]
    # The reprojection methods need corners: skipped, saying why.
    assert results["ceres.rp1"]["status"] == "skipped"
    assert "corners" in results["ceres.rp1"]["message"]
    assert results["ceres.rp1"]["X"] is None
    rec = out["recommended"]
    assert rec["method"] in methods and rec["unit"] == "mm"
    assert out["results"][rec["index"]]["method"] == rec["method"]


def test_report_and_pose_advice(tmp_path):
    """report= writes the page calibrate --report writes (the browser checks
    are in tests/scenarios/report_test.cc); the pose advice comes with the result."""
    base_from_tool, cam_from_target, X, Z = eye_in_hand_scene(np.random.default_rng(3))
    out = rwhe.calibrate_poses(base_from_tool, cam_from_target, methods=["opencv.park"],
                               holdout=False, report=tmp_path / "rep")
    page = (tmp_path / "rep" / "report.html").read_text()
    assert out["report"] == str(tmp_path / "rep" / "report.html")
    for section in ("summary", "methods", "recommendation", "residuals", "views", "poses",
                    "advice"):
        assert f'<section id="{section}">' in page
    assert "Pose-only dataset: there are no images" in page
    assert out["pose_advice"]["lines"][0].startswith("pose set: 10 views")
    assert out["pose_advice"]["warnings"] == []
    assert rwhe.calibrate_poses(base_from_tool, cam_from_target, methods=["opencv.park"],
                                holdout=False)["report"] is None
    (tmp_path / "a_file").write_text("x")
    with pytest.raises(rwhe.InputError, match="report= .*a_file is a file: give a folder"):
        rwhe.calibrate_poses(base_from_tool, cam_from_target, methods=["opencv.park"],
                             holdout=False, report=tmp_path / "a_file")


def test_pose_only_lists_of_matrices_and_holdout():
    base_from_tool, cam_from_target, X, Z = eye_in_hand_scene(np.random.default_rng(11), views=8)
    out = rwhe.calibrate_poses([m.tolist() for m in base_from_tool], list(cam_from_target),
                               methods="opencv.park,rwhe.shah", holdout=True, folds=0)
    for r in out["results"]:
        assert r["status"] == "ok", r["message"]
        assert max_gap(r["X"], X) < 1e-6
        assert r["holdout"]["folds"] == 8 and r["holdout"]["folds_solved"] == 8
        assert r["uncertainty"]["source"] == "jackknife"
        assert set(r["sigma"]["X"]) == {"rotation_deg", "translation_mm"}
        assert r["sigma"]["X"]["rotation_deg"].shape == (3,)
        assert r["sigma"]["X"]["translation_mm"].max() < 1e-6
        assert r["uncertainty"]["covariance"]["X"].shape == (6, 6)
    assert "held-out" in out["recommended"]["rule"]


def test_pose_only_noisy_gives_error_bars():
    rng = np.random.default_rng(5)
    base_from_tool, cam_from_target, X, Z = eye_in_hand_scene(rng, views=15)
    noisy = np.array([rigid(m[:3, :3] @ rotation(rng, 0, 1e-3), m[:3, 3] + rng.normal(0, 1e-4, 3))
                      for m in cam_from_target])
    out = rwhe.calibrate_poses(base_from_tool, noisy, methods=["ceres.zc2_block", "rwhe.li"],
                               holdout=True, threads=2)
    for r in out["results"]:
        assert r["status"] == "ok", r["message"]
        assert max_gap(r["X"][:3, 3], X[:3, 3]) < 1e-3  # 0.1 mm noise per pose
        assert rotation_deg(r["X"], X) < 0.1
        sigma = r["sigma"]["X"]
        assert np.all(sigma["rotation_deg"] > 0) and np.all(sigma["translation_mm"] > 0)
        assert np.all(sigma["translation_mm"] < 1.0)  # mm
    assert out["results"][0]["uncertainty_jacobian"]["source"] == "jacobian"


def test_pose_only_eye_to_hand():
    rng = np.random.default_rng(3)
    base_from_cam = rigid(rotation(rng), [1.0, 0.2, 0.6])
    tool_from_target = rigid(rotation(rng), [0.0, 0.02, 0.1])
    base_from_tool = np.array([random_rigid(rng) for _ in range(10)])
    cam_from_target = np.array(
        [np.linalg.inv(base_from_cam) @ a @ tool_from_target for a in base_from_tool]
    )
    out = rwhe.calibrate_poses(base_from_tool, cam_from_target, setup="eye_to_hand",
                               methods=["opencv.park", "rwhe.li"])
    assert out["setup"] == "eye_to_hand"
    assert out["X_name"] == "base_from_cam" and out["Z_name"] == "tool_from_target"
    for r in out["results"]:
        assert r["status"] == "ok", r["message"]
        assert max_gap(r["X"], base_from_cam) < 1e-6, r["method"]
        assert max_gap(r["Z"], tool_from_target) < 1e-6, r["method"]
        np.testing.assert_allclose(r["base_from_cam"], r["X"])
        np.testing.assert_allclose(r["tool_from_target"], r["Z"])
    # The same data read as eye-in-hand does not fit: refused, saying so.
    with pytest.raises(rwhe.InputError, match=r"motions disagree|eye_to_hand"):
        rwhe.calibrate_poses(base_from_tool, cam_from_target, methods=["opencv.park"])


def test_inverted_robot_poses_are_named():
    a, b, _, _ = eye_in_hand_scene(np.random.default_rng(2), views=8)
    with pytest.raises(rwhe.InputError) as e:
        rwhe.calibrate_poses(np.linalg.inv(a), b, methods=["opencv.park"])
    message = str(e.value)
    assert message.startswith("calibrate_poses: "), message
    assert "pass np.linalg.inv(base_from_tool)" in message, message
    assert "of the motion pairs agree" in message, message
    # In the arguments' words, not the manifest's.
    for manifest_word in ("robot_poses", "dataset.yaml", "manifest", "--"):
        assert manifest_word not in message, message


def test_pose_diagnosis_speaks_of_the_arguments():
    """Every verdict of the motion diagnosis in calibrate_poses' terms."""
    a, b, _, _ = eye_in_hand_scene(np.random.default_rng(2), views=8)
    # Robot translations in mm: refused before the solve, naming the array
    # and the (0-based) index.
    millimetres = a.copy()
    millimetres[:, :3, 3] *= 1000
    with pytest.raises(rwhe.InputError) as e:
        rwhe.calibrate_poses(millimetres, b, methods=["opencv.park"])
    message = str(e.value)
    assert re.match(r"base_from_tool\[\d\]: the translation is .* m from the origin", message)
    assert "look like millimetres" in message and "base_from_tool[:, :3, 3] / 1000" in message
    # The camera poses inverted: the motion pairs cannot tell it from the
    # other setup, so both are named.
    with pytest.raises(rwhe.InputError) as e:
        rwhe.calibrate_poses(a, np.linalg.inv(b), methods=["opencv.park"])
    message = str(e.value)
    assert message.startswith("calibrate_poses: "), message
    assert ("if cam_from_target holds target_from_cam, pass np.linalg.inv(cam_from_target)"
            in message), message
    assert "robot_poses" not in message and "camera_poses" not in message, message
    assert "manifest" not in message and "dataset.yaml" not in message, message
    # The other setup: eye-to-hand poses given as eye-in-hand.
    rng = np.random.default_rng(5)
    base_from_cam = rigid(rotation(rng), [1.2, 0.3, 0.6])
    tool_from_target = rigid(rotation(rng), [0.0, 0.02, 0.1])
    a2 = np.array([random_rigid(rng) for _ in range(8)])
    b2 = np.array([np.linalg.inv(base_from_cam) @ t @ tool_from_target for t in a2])
    with pytest.raises(rwhe.InputError) as e:
        rwhe.calibrate_poses(a2, b2, methods=["opencv.park"])
    message = str(e.value)
    assert "setup='eye_to_hand'" in message, message
    assert "set setup:" not in message and "manifest" not in message, message
    out = rwhe.calibrate_poses(a2, b2, setup="eye_to_hand", methods=["opencv.park"])
    assert max_gap(out["results"][0]["X"], base_from_cam) < 1e-6
    # Robot translations 1000 times too small (given in km): the diagnosis' verdict.
    kilometres = a.copy()
    kilometres[:, :3, 3] /= 1000
    with pytest.raises(rwhe.InputError) as e:
        rwhe.calibrate_poses(kilometres, b, methods=["opencv.park"])
    message = str(e.value)
    assert "base_from_tool's translations are not in metres" in message, message
    assert "base_from_tool[:, :3, 3] * 1000" in message, message
    # Motions that nothing explains: the pairing of the arrays.
    shuffled = b[[1, 0, 3, 2, 5, 4, 7, 6]]
    with pytest.raises(rwhe.InputError) as e:
        rwhe.calibrate_poses(a, shuffled, methods=["opencv.park"])
    message = str(e.value)
    assert "base_from_tool[i] and cam_from_target[i]" in message, message
    assert "robot_poses" not in message and "line of" not in message, message


def test_pose_diagnosis_scale_shift_and_accept():
    """A board size off, arrays shifted by one, and accept_inconsistent."""
    a, b, x, _ = eye_in_hand_scene(np.random.default_rng(4), views=10)
    # The camera poses computed with a board 1.8 times too large.
    scaled = b.copy()
    scaled[:, :3, 3] *= 1.8
    with pytest.raises(rwhe.InputError) as e:
        rwhe.calibrate_poses(a, scaled, methods=["opencv.park"], holdout=False)
    message = str(e.value)
    assert "cam_from_target's translations are 1.8 times the robot's" in message, message
    assert "divided by 1.8" in message, message
    # The arrays shifted by one: camera pose i belongs to robot pose i + 1.
    with pytest.raises(rwhe.InputError) as e:
        rwhe.calibrate_poses(a[:-1], b[1:], methods=["opencv.park"], holdout=False)
    message = str(e.value)
    assert "cam_from_target[i] fits base_from_tool[i + 1]" in message, message
    assert "base_from_tool[1:] and cam_from_target[:-1]" in message, message
    # accept_inconsistent: the run goes on, the finding among the warnings.
    out = rwhe.calibrate_poses(a, scaled, methods=["opencv.park"], holdout=False,
                               accept_inconsistent=True)
    assert any("accept_inconsistent=True" in w for w in out["warnings"]), out["warnings"]
    with pytest.raises(rwhe.InputError, match="accept_inconsistent"):
        rwhe.calibrate_poses(a, b, accept_inconsistent="yes")
    # A size 3% off: a warning with the estimate, X still solved.
    near = b.copy()
    near[:, :3, 3] *= 1.03
    out = rwhe.calibrate_poses(a, near, methods=["opencv.park"], holdout=False)
    assert any("1.03" in w and "times the robot's" in w for w in out["warnings"]), out["warnings"]


# --- image calibration ------------------------------------------------------


def test_calibrate_manifest_recovers_ground_truth():
    out = rwhe.calibrate(SIM_CHESSBOARD, methods=["opencv.park", "ceres.rp1"], holdout=False,
                         threads=2)
    assert out["dataset"] == "sim_chessboard"
    assert out["views_used"] == 12 and out["total_views"] == 12
    assert len(out["view_names"]) == 12 and len(out["views"]) == 12
    assert all(v["used"] and v["corners"] == 54 for v in out["views"])
    cam = out["camera"]
    assert cam["estimated"] and cam["K"].shape == (3, 3)
    assert abs(cam["K"][0, 0] - 900) < 1.0 and abs(cam["K"][0, 2] - 512) < 1.0  # renderer's K
    truth = rwhe.load_dataset(SIM_CHESSBOARD)["ground_truth"]
    results = by_method(out)
    for name, r in results.items():
        assert r["status"] == "ok", r["message"]
        # Measured: X within 0.04 mm and 0.0012 deg of the truth, both methods.
        assert 1e3 * np.linalg.norm(r["X"][:3, 3] - truth["X"][:3, 3]) < 0.3, name
        assert rotation_deg(r["X"], truth["X"]) < 0.01, name
        assert 1e3 * np.linalg.norm(r["Z"][:3, 3] - truth["Z"][:3, 3]) < 0.5, name
        assert r["metrics"]["AXZB"]["e_at_mm"] < 0.3
        assert r["view_rrmse_px"].shape == (12,)
        assert r["metrics"]["AXZB"]["rrmse_px"] < 0.05  # measured 0.005 px
        assert r["holdout"] is None
    # rp1 gives Jacobian error bars without folds; Park none.
    assert results["ceres.rp1"]["uncertainty"]["source"] == "jacobian"
    assert results["ceres.rp1"]["sigma"]["X"]["translation_mm"].shape == (3,)
    assert results["opencv.park"]["sigma"] is None
    rec = out["recommended"]
    assert rec["method"] in results and rec["unit"] == "px"
    assert "in-sample" in rec["rule"]


def test_calibrate_manifest_with_known_intrinsics(tmp_path):
    camera = tmp_path / "camera.yaml"
    camera.write_text(
        "%YAML:1.0\n---\n"
        "image_width: 1024\nimage_height: 768\n"
        "camera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
        "   data: [900., 0., 512., 0., 900., 384., 0., 0., 1.]\n"
        "distortion_coefficients: !!opencv-matrix\n   rows: 1\n   cols: 5\n   dt: d\n"
        "   data: [-0.15, 0.05, 0.001, -0.0005, 0.]\n"
    )
    out = rwhe.calibrate(SIM_CHESSBOARD, methods="opencv.park", intrinsics=camera, holdout=False,
                         keep_all_views=True, threads=2)
    assert out["camera"]["estimated"] is False
    np.testing.assert_allclose(out["camera"]["K"][0], [900, 0, 512])
    assert out["screening"] is None
    truth = rwhe.load_dataset(SIM_CHESSBOARD)["ground_truth"]
    r = out["results"][0]
    assert r["status"] == "ok", r["message"]
    assert 1e3 * np.linalg.norm(r["X"][:3, 3] - truth["X"][:3, 3]) < 0.3


def test_calibrate_board_size_off_warns_and_fit_board_scale_fits_it(tmp_path):
    """sim_chessboard with square_size 2.5% too large: a warning with the size
    the motions give; fit_board_scale=True: rp1 fits the scale and X."""
    import shutil
    folder = tmp_path / "off"
    shutil.copytree(SIM_CHESSBOARD.parent, folder)
    manifest = folder / "dataset.yaml"
    manifest.write_text(manifest.read_text().replace("square_size: 0.03", "square_size: 0.03075"))
    out = rwhe.calibrate(manifest, methods="opencv.park", holdout=False, threads=2)
    assert any("board.square_size is probably 0.03000 m" in w and "fit_board_scale=True" in w
               for w in out["warnings"]), out["warnings"]
    truth = rwhe.load_dataset(SIM_CHESSBOARD)["ground_truth"]
    fit = rwhe.calibrate(manifest, methods="opencv.park,ceres.rp1", holdout=False, threads=2,
                         fit_board_scale=True)
    rp1 = by_method(fit)["ceres.rp1"]
    assert rp1["board_scale"]["value"] == pytest.approx(1 / 1.025, abs=2e-3), rp1["board_scale"]
    assert 1e3 * np.linalg.norm(rp1["X"][:3, 3] - truth["X"][:3, 3]) < 0.5
    assert not any("board.square_size" in w for w in fit["warnings"]), fit["warnings"]
    with pytest.raises(rwhe.InputError, match="fit_board_scale"):
        rwhe.calibrate(manifest, fit_board_scale="yes")


# --- bad input --------------------------------------------------------------


def scene():
    return eye_in_hand_scene(np.random.default_rng(1), views=6)[:2]


def test_wrong_shape_raises():
    a, b = scene()
    with pytest.raises(rwhe.InputError, match=r"base_from_tool: expected shape \(N, 4, 4\).*\(6, 4, 3\)"):
        rwhe.calibrate_poses(a[:, :, :3], b)
    with pytest.raises(rwhe.InputError, match=r"cam_from_target.*single 4x4 matrix"):
        rwhe.calibrate_poses(a, b[0])
    with pytest.raises(ValueError, match=r"cannot be read as an array of numbers"):
        rwhe.calibrate_poses([[1, 2], [3]], b)
    with pytest.raises(rwhe.InputError, match=r"base_from_tool.*got None"):
        rwhe.calibrate_poses(None, b)


def test_nan_and_non_rigid_raise():
    a, b = scene()
    bad = a.copy()
    bad[3, 0, 1] = np.nan
    with pytest.raises(rwhe.InputError, match=r"base_from_tool\[3\] is not a rigid transform.*NaN"):
        rwhe.calibrate_poses(bad, b)
    scaled = b.copy()
    scaled[2, :3, :3] *= 1.1
    with pytest.raises(rwhe.InputError, match=r"cam_from_target\[2\].*not orthonormal"):
        rwhe.calibrate_poses(a, scaled)
    mirrored = b.copy()
    mirrored[1, :3, 0] *= -1
    with pytest.raises(rwhe.InputError, match=r"cam_from_target\[1\].*reflection"):
        rwhe.calibrate_poses(a, mirrored)


def test_counts_that_differ_raise():
    a, b = scene()
    with pytest.raises(rwhe.InputError, match=r"base_from_tool has 6 poses and cam_from_target 5"):
        rwhe.calibrate_poses(a, b[:5])
    with pytest.raises(rwhe.InputError, match=r"at least 3"):
        rwhe.calibrate_poses(a[:2], b[:2])


def test_bad_options_raise():
    """Every bad argument is an rwhe.InputError naming the argument."""
    a, b = scene()
    bad = [
        (dict(methods=["nosuch"]), [r"^methods: unknown solver 'nosuch'", r"opencv\.park"]),
        (dict(methods="opencv.park,nosuch"), [r"^methods: unknown solver 'nosuch'"]),
        (dict(methods=3), [r"^methods: expected a list", "got int"]),
        (dict(methods=""), [r"^methods: names no method"]),
        (dict(init="nosuch"), [r"^init: unknown solver 'nosuch'", r"known: "]),
        (dict(init=3), [r"^init: expected a method name \(a str\), got int"]),
        (dict(setup="eye_on_hand"), [r"^setup: expected 'eye_in_hand'", "'eye_on_hand'"]),
        (dict(setup=None), [r"^setup: expected 'eye_in_hand' or 'eye_to_hand' \(a str\)"]),
        (dict(folds=2), [r"^folds: expected 0 .* at least 3, got 2"]),
        (dict(folds=-1), [r"^folds: "]),
        (dict(folds=2.5), [r"^folds: expected an integer, got float 2\.5"]),
        (dict(folds="10"), [r"^folds: expected an integer, got str"]),
        (dict(folds=2**40), [r"^folds: 1099511627776 is out of range"]),
        (dict(threads=-1), [r"^threads: expected 0 \(all cores\) or more, got -1"]),
        (dict(threads=True), [r"^threads: expected an integer, got bool"]),
        (dict(max_iterations=0), [r"^max_iterations: expected at least 1, got 0"]),
        (dict(holdout="no"), [r"^holdout: expected True or False, got str"]),
        (dict(keep_all_views=1), [r"^keep_all_views: expected True or False, got int"]),
        (dict(ground_truth=np.eye(4)), [r"^ground_truth: expected a pair \(X, Z\)"]),
        (dict(ground_truth=(np.eye(4), np.eye(3))), [r"^ground_truth Z: expected a 4x4 matrix"]),
        (dict(report=3), [r"^report: expected a path"]),
    ]
    for kwargs, parts in bad:
        with pytest.raises(rwhe.InputError) as e:
            rwhe.calibrate_poses(a, b, **kwargs)
        for part in parts:
            assert re.search(part, str(e.value)), (kwargs, str(e.value))
    # numpy integers and bools are arguments like Python's.
    out = rwhe.calibrate_poses(a, b, methods="opencv.park", folds=np.int64(3), threads=np.int32(1),
                               holdout=np.bool_(True), keep_all_views=np.bool_(True))
    assert out["results"][0]["holdout"]["folds"] == 3


def test_calibrate_arguments_raise_in_python_words(tmp_path):
    """calibrate() and load_dataset(): InputError naming the argument, never a flag."""
    bad = [
        (dict(methods="nosuch"), [r"^methods: unknown solver 'nosuch'"]),
        (dict(detector="nosuch"), [r"^detector: unknown detector 'nosuch'", "chessboard"]),
        (dict(detector=None), [r"^detector: expected 'auto' or a name"]),
        (dict(detector="charuco", methods="opencv.park"),
         [r"^detector='charuco' cannot read board\.type 'chessboard'",
          r"use detector='auto' or detector='chessboard'"]),
        (dict(folds=1), [r"^folds: "]),
        (dict(intrinsics=3), [r"^intrinsics: expected a path"]),
        (dict(report=[]), [r"^report: expected a path"]),
    ]
    for kwargs, parts in bad:
        with pytest.raises(rwhe.InputError) as e:
            rwhe.calibrate(SIM_CHESSBOARD, **kwargs)
        for part in parts:
            assert re.search(part, str(e.value)), (kwargs, str(e.value))
        assert "--" not in str(e.value), (kwargs, str(e.value))
    missing = tmp_path / "nowhere" / "dataset.yaml"
    with pytest.raises(rwhe.InputError) as e:
        rwhe.load_dataset(missing)
    assert "dataset.yaml: no such file (pass path=, the path of a dataset.yaml" in str(e.value)
    with pytest.raises(rwhe.InputError) as e:
        rwhe.calibrate(missing)
    assert "dataset.yaml: no such file (pass manifest=, the path of a dataset.yaml" in str(e.value)
    # A pose file in millimetres declared in metres: the block to set, not a flag.
    (tmp_path / "robot.txt").write_text("1 0 0 850 0 1 0 -120 0 0 1 430 0 0 0 1\n" * 4)
    (tmp_path / "cam.txt").write_text("1 0 0 0 0 1 0 0 0 0 1 0.5 0 0 0 1\n" * 4)
    (tmp_path / "dataset.yaml").write_text(
        "robot_poses: {file: robot.txt, frame: base_from_tool, units: m}\n"
        "camera_poses: {file: cam.txt, frame: cam_from_target, units: m}\n")
    with pytest.raises(rwhe.InputError) as e:
        rwhe.calibrate(tmp_path / "dataset.yaml", methods="opencv.park")
    assert "look like millimetres: set robot_poses.units: mm in the manifest" in str(e.value)
    assert "--" not in str(e.value) and "pose block" not in str(e.value)


def test_python_words_translate_every_flag():
    """The table that turns the library's flags into arguments (core/python)."""
    words = rwhe._rwhe._python_words
    assert words("x.yaml: no such file (pass --dataset PATH/dataset.yaml)", "path") == (
        "x.yaml: no such file (pass path=, the path of a dataset.yaml or of its folder)")
    assert words("visp.handeye left out of --methods all with 40 views; name it in --methods to "
                 "run it", "manifest") == (
        "visp.handeye left out of methods='all' with 40 views; name it in methods= to run it")
    assert words("supply a camera: block in d.yaml or calibrate --intrinsics FILE", "manifest") \
        == "supply a camera: block in d.yaml or intrinsics=FILE"
    assert words("check the board and --detector.", "manifest") == (
        "check the board and the detector= argument.")
    for flag, argument in (("--threads", "threads="), ("--folds", "folds="), ("--init", "init="),
                           ("--report", "report="), ("--no-holdout", "holdout=False"),
                           ("--keep-all-views", "keep_all_views=True"),
                           ("--max-iterations", "max_iterations=")):
        assert words("use " + flag + " 3", "manifest") == "use " + argument + " 3"
    # What a message quotes from the user's files is left alone.
    assert words("robot.txt:3: '--abc' is not a number", "manifest") == (
        "robot.txt:3: '--abc' is not a number")


def test_degenerate_motion_raises():
    a, b = scene()
    # The tool only translates: X's rotation is undetermined.
    a_translating = np.array([rigid(np.eye(3), m[:3, 3]) for m in a])
    b_translating = np.array([rigid(np.eye(3), m[:3, 3]) for m in b])
    with pytest.raises(rwhe.InputError, match=r"degenerate robot motion"):
        rwhe.calibrate_poses(a_translating, b_translating)


def test_missing_files_raise(tmp_path):
    missing = tmp_path / "nowhere" / "dataset.yaml"
    with pytest.raises(rwhe.InputError, match=r"nowhere/dataset\.yaml: no such file"):
        rwhe.load_dataset(missing)
    with pytest.raises(rwhe.InputError, match=r"nowhere/dataset\.yaml: no such file"):
        rwhe.calibrate(missing, methods="opencv.park")
    with pytest.raises(rwhe.InputError, match=r"folder without a dataset\.yaml"):
        rwhe.calibrate(tmp_path)
    with pytest.raises(rwhe.InputError, match=r"nocamera\.yaml: camera file not found"):
        rwhe.calibrate(SIM_CHESSBOARD, intrinsics=tmp_path / "nocamera.yaml")
    with pytest.raises(rwhe.InputError, match=r"manifest: expected a path"):
        rwhe.calibrate(3)
    with pytest.raises(ValueError, match=r"unknown detector 'nosuch'.*chessboard"):
        rwhe.calibrate(SIM_CHESSBOARD, detector="nosuch")
    with pytest.raises(rwhe.InputError, match=r"charuco"):
        rwhe.calibrate(SIM_CHESSBOARD, detector="charuco", methods="opencv.park")


def test_bad_manifest_raises_with_the_field(tmp_path):
    manifest = tmp_path / "dataset.yaml"
    manifest.write_text(SIM_CHESSBOARD.read_text().replace("square_size: 0.03", "square_size: -1"))
    # The pose file is missing from the copy: named first.
    with pytest.raises(rwhe.InputError, match=r"RobotPosesVec\.txt: cannot open the pose file"):
        rwhe.load_dataset(manifest)
    poses = SIM_CHESSBOARD.parent / "RobotPosesVec.txt"
    (tmp_path / "RobotPosesVec.txt").write_text(poses.read_text())
    with pytest.raises(rwhe.InputError, match=r"'images\[0\]': image file not found: .*im_01\.png"):
        rwhe.load_dataset(manifest)
    for image in sorted(SIM_CHESSBOARD.parent.glob("im_*.png")):
        (tmp_path / image.name).symlink_to(image)
    with pytest.raises(rwhe.InputError, match=r"square_size"):
        rwhe.load_dataset(manifest)


def plan_tool():
    """build/bin/plan, beside the calibrate tool ctest names."""
    calibrate = os.environ.get("RWHE_CALIBRATE")
    if not calibrate:
        pytest.skip("RWHE_CALIBRATE is not set (ctest sets it): no plan tool to compare with")
    return str(pathlib.Path(calibrate).with_name("plan"))


def test_plan_gives_the_plan_tool_s_poses(tmp_path):
    out = tmp_path / "poses.txt"
    p = rwhe.plan(SIM_CHESSBOARD, views=6, candidates=300, out=out, pose_format="xyz_quat_xyzw")
    poses = p["base_from_tool"]
    assert poses.shape == (6, 4, 4) and p["cam_from_target"].shape == (6, 4, 4)
    for a in poses:
        np.testing.assert_allclose(a[:3, :3] @ a[:3, :3].T, np.eye(3), atol=1e-12)
    sigma = p["predicted_sigma"]["X"]["translation_mm"]
    assert len(sigma) == 3 and all(0 < s < 10 for s in sigma)
    assert len(p["predicted_sigma"]["Z"]["rotation_deg"]) == 3
    assert p["x_and_z_from"] == "the manifest's ground_truth"
    assert p["path_m"] > 0 and p["candidates"] > 100
    assert any("pose set" in line or "rotation" in line for line in p["advice"])
    # The same plan as the tool's, byte for byte (one front door).
    tool_out = tmp_path / "tool.txt"
    r = subprocess.run([plan_tool(), "--dataset", str(SIM_CHESSBOARD), "--views", "6",
                        "--candidates", "300", "--out", str(tool_out),
                        "--pose-format", "xyz_quat_xyzw"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert out.read_text() == tool_out.read_text()
    rows = [list(map(float, line.split())) for line in out.read_text().splitlines()
            if not line.startswith("#")]
    assert len(rows) == 6
    for row, a in zip(rows, poses):
        np.testing.assert_allclose(row[:3], a[:3, 3], atol=1e-15)


def test_plan_next_lowers_the_predicted_sigma():
    p = rwhe.plan(SIM_CHESSBOARD, next=2, candidates=300)
    assert p["base_from_tool"].shape == (2, 4, 4)
    before = sum(s ** 2 for s in p["before"]["X"]["translation_mm"])
    after = [sum(s ** 2 for s in step["X"]["translation_mm"]) for step in p["after_each"]]
    assert len(after) == 2 and before > after[0] > after[1]


def test_plan_bad_arguments_name_them():
    for kwargs, word in [({"views": 2}, "views"), ({"next": 0}, "next"),
                         ({"pixel_sigma": "half"}, "pixel_sigma"),
                         ({"robot_noise": "some"}, "robot_noise"),
                         ({"workspace": (0, 0, 0, 1, 1)}, "workspace"),
                         ({"pose_format": "euler"}, "pose_format"),
                         ({"min_distance": float("nan")}, "min_distance")]:
        with pytest.raises(rwhe.InputError, match=word):
            rwhe.plan(SIM_CHESSBOARD, **kwargs)
    with pytest.raises(rwhe.InputError, match="no such file"):
        rwhe.plan(SIM_CHESSBOARD.parent / "missing.yaml")


def test_plan_stops_on_ctrl_c():
    child = subprocess.Popen(
        [sys.executable, "-c",
         "import sys, rwhe\n"
         "print('start', file=sys.stderr, flush=True)\n"
         "try:\n"
         "    rwhe.plan(sys.argv[1], views=15, candidates=20000)\n"
         "    print('finished', file=sys.stderr, flush=True)\n"
         "except KeyboardInterrupt:\n"
         "    print('interrupted', file=sys.stderr, flush=True)\n", str(SIM_CHESSBOARD)],
        stderr=subprocess.PIPE, text=True, env=dict(os.environ))
    try:
        assert child.stderr.readline().strip() == "start"
        time.sleep(3)  # past the camera's calibration (0.3 s), well into the search (12 s)
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        line = child.stderr.readline().strip()
        latency = time.monotonic() - sent
        assert line == "interrupted"
        assert latency < 0.5, f"{1e3 * latency:.0f} ms"
        assert child.wait(timeout=30) == 0
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
