"""`pip install .` into a fresh venv, then the package from there (issue 24's
"Done when"): import rwhe, its metadata, its types, and a calibration of
datasets/sim_chessboard from outside the source tree, with every rwhe
library (visp.handeye's module included) loaded from the venv.

Slow (it builds the module with scikit-build-core: pyproject.toml): not in
the default ctest run but its own, `ctest --test-dir build -C pip` (.ci/run
runs it). ccache is used when present (CMAKE_*_COMPILER_LAUNCHER in the
build's environment); the wheel's build folder stays in build-wheel/, so a
second install compiles only what changed. Measured on the 2-core machine:
from cold (no build-wheel/, nothing in ccache) 1562-1777 s wall at load
7-17 (461 s of CPU); ccache warm and no build-wheel/ (a fresh clone) 33 s;
build-wheel/ kept 31 s (load 2.5-3.4; most of it the venv and numpy).
    /usr/bin/python3 -m pytest -s tests/python/test_pip_install.py
"""

import os
import pathlib
import shutil
import subprocess
import sys
import textwrap
import time

import pytest

SOURCE_DIR = pathlib.Path(__file__).resolve().parents[2]

CHECK = textwrap.dedent("""
    import importlib.metadata, json, os, sys
    import numpy as np
    import rwhe
    venv = os.path.realpath(sys.prefix)
    here = os.path.realpath(rwhe.__file__)
    assert here.startswith(venv + os.sep), f"rwhe imported from {here}, not the venv {venv}"
    assert importlib.metadata.version("rwhe") == rwhe.__version__, importlib.metadata.version("rwhe")
    package = os.path.dirname(here)
    for f in ("py.typed", "_rwhe.pyi"):
        assert os.path.exists(os.path.join(package, f)), f
    out = rwhe.calibrate(sys.argv[1], methods="opencv.park,ceres.rp1,visp.handeye",
                         holdout=False)
    best = out.best
    truth = rwhe.load_dataset(sys.argv[1])["ground_truth"]["X"]
    assert 1e3 * np.abs(best["X"][:3, 3] - truth[:3, 3]).max() < 0.5, best["X"]
    visp = [r for r in out["results"] if r["method"] == "visp.handeye"][0]
    assert visp["status"] == "ok", visp["message"]
    with open("/proc/self/maps") as maps:
        libs = {line.split()[-1] for line in maps if "librwhe" in line}
    assert any(l.endswith("librwhe_solvers_visp.so") for l in libs), libs
    assert all(os.path.realpath(l).startswith(package + os.sep) for l in libs), libs
    json.loads(out.to_json())
    print("pip install: ok", rwhe.__version__, best["method"], len(libs), "libraries from", package)
""")


def test_pip_install_into_a_fresh_venv(tmp_path):
    python = os.environ.get("RWHE_VENV_PYTHON", "/usr/bin/python3")
    probe = subprocess.run([python, "-c", "import venv, ensurepip"], capture_output=True)
    if probe.returncode != 0:
        pytest.fail(f"{python} cannot make a venv with pip (Debian: python3-venv): "
                    f"{probe.stderr.decode()[-300:]}")
    venv = tmp_path / "venv"
    subprocess.run([python, "-m", "venv", str(venv)], check=True)
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)  # not the build tree's module
    if shutil.which("ccache"):
        env.setdefault("CMAKE_CXX_COMPILER_LAUNCHER", "ccache")
        env.setdefault("CMAKE_C_COMPILER_LAUNCHER", "ccache")
        env.setdefault("CCACHE_BASEDIR", str(SOURCE_DIR))
    start = time.monotonic()
    install = subprocess.run([str(venv / "bin" / "pip"), "install", "--quiet", str(SOURCE_DIR)],
                             env=env, capture_output=True, text=True)
    seconds = time.monotonic() - start
    assert install.returncode == 0, install.stdout[-3000:] + install.stderr[-3000:]
    print(f"pip install . took {seconds:.0f} s (load {os.getloadavg()[0]:.1f})")
    # From a folder outside the checkout, with the dataset's path given: the
    # venv's rwhe, not the source tree's core/python/rwhe.
    run = subprocess.run([str(venv / "bin" / "python"), "-c", CHECK,
                          str(SOURCE_DIR / "datasets" / "sim_chessboard")],
                         cwd=tmp_path, env=env, capture_output=True, text=True)
    assert run.returncode == 0 and "pip install: ok" in run.stdout, run.stdout + run.stderr
    print(run.stdout.strip())
    # The Done-when line as the issue gives it, from the checkout.
    done = subprocess.run([str(venv / "bin" / "python"), "-c",
                           "import rwhe; rwhe.calibrate('datasets/sim_chessboard')"],
                          cwd=SOURCE_DIR, env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-3000:]
