# ctest driver of the installed Python module: cmake -DBUILD_DIR=<rwhe build>
# -DWORK_DIR=<scratch, in the build tree> -DPYTHON=<interpreter>
# -DPYTHON_DIR=<the package's folder under the prefix, lib/python3.X/dist-packages>
# -P run_install.cmake. Installs the build into WORK_DIR/prefix (its own,
# not the consumer test's), then runs the interpreter from outside the
# build tree with only that prefix's package folder on PYTHONPATH: import
# rwhe, check its registries and calibrate a small pose-only problem.
foreach(var BUILD_DIR WORK_DIR PYTHON PYTHON_DIR)
  if(NOT ${var})
    message(FATAL_ERROR "run_install.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")

execute_process(COMMAND ${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${prefix}"
  RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT code EQUAL 0)
  message(FATAL_ERROR "python install test: install failed (${code}):\n${out}\n${err}")
endif()
if(NOT EXISTS "${prefix}/${PYTHON_DIR}/rwhe/__init__.py")
  message(FATAL_ERROR "python install test: ${PYTHON_DIR}/rwhe/__init__.py is not installed in ${prefix}")
endif()
file(GLOB modules "${prefix}/${PYTHON_DIR}/rwhe/_rwhe*.so")
if(NOT modules)
  message(FATAL_ERROR "python install test: no _rwhe extension in ${prefix}/${PYTHON_DIR}/rwhe")
endif()

# The build tree must not be what is imported: the script checks where rwhe
# and its libraries come from.
file(WRITE "${WORK_DIR}/check.py" [=[
import os, sys
import numpy as np
import rwhe

prefix = os.path.realpath(sys.argv[1])
here = os.path.realpath(rwhe.__file__)
assert here.startswith(prefix + os.sep), f"rwhe imported from {here}, not from {prefix}"
with open("/proc/self/maps") as maps:
    libs = {line.split()[-1] for line in maps if "librwhe" in line}
assert libs and all(os.path.realpath(l).startswith(prefix + os.sep) for l in libs), libs
assert rwhe.builtin_plugins_loaded()
names = {m["name"] for m in rwhe.methods()}
assert {"opencv.park", "rwhe.li", "ceres.rp1", "visp.handeye"} <= names, names
assert {"chessboard", "charuco", "apriltag"} <= set(rwhe.detectors())

def rot(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k

def rigid(r, t):
    m = np.eye(4); m[:3, :3] = r; m[:3, 3] = t
    return m

X = rigid(rot([1, 2, 3], 0.7), [0.05, -0.03, 0.09])
Z = rigid(rot([3, -1, 1], 2.0), [0.8, 0.1, 0.05])
A = [rigid(rot([np.cos(k), np.sin(k), 0.5], 0.4 + 0.2 * k), [0.1 * k, 0.3, 0.05 * k]) for k in range(6)]
B = [np.linalg.inv(X) @ np.linalg.inv(a) @ Z for a in A]
out = rwhe.calibrate_poses(A, B, methods=["opencv.park", "rwhe.li"])
for r in out["results"]:
    assert r["status"] == "ok", r["message"]
    assert np.abs(r["X"] - X).max() < 1e-6 and np.abs(r["Z"] - Z).max() < 1e-6, r["method"]
try:
    rwhe.calibrate_poses(np.zeros((6, 3, 4)), B)
    raise AssertionError("a (6, 3, 4) array was accepted")
except rwhe.InputError as e:
    assert "(N, 4, 4)" in str(e), e
print(f"python install: ok (rwhe {rwhe.__version__} from {os.path.dirname(here)}, "
      f"{len(names)} methods, recommended {out['recommended']['method']})")
]=])

# From the scratch folder, with only the prefix's packages on PYTHONPATH.
execute_process(COMMAND ${CMAKE_COMMAND} -E env "PYTHONPATH=${prefix}/${PYTHON_DIR}"
                        PYTHONDONTWRITEBYTECODE=1 PYTHONNOUSERSITE=1
                        "${PYTHON}" -c "import rwhe"
  WORKING_DIRECTORY "${WORK_DIR}" RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT code EQUAL 0)
  message(FATAL_ERROR "python install test: python3 -c \"import rwhe\" failed (${code}):\n${out}\n${err}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E env "PYTHONPATH=${prefix}/${PYTHON_DIR}"
                        PYTHONDONTWRITEBYTECODE=1 PYTHONNOUSERSITE=1
                        "${PYTHON}" "${WORK_DIR}/check.py" "${prefix}"
  WORKING_DIRECTORY "${WORK_DIR}" RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT code EQUAL 0 OR NOT out MATCHES "python install: ok")
  message(FATAL_ERROR "python install test: the installed module failed (${code}):\n${out}\n${err}")
endif()
message(STATUS "${out}")
file(REMOVE_RECURSE "${WORK_DIR}")
