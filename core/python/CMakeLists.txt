# The Python package rwhe: rwhe/__init__.py around the pybind11 extension
# rwhe._rwhe (rwhe_module.cc). In the build tree it is assembled in
# ${CMAKE_BINARY_DIR}/python/rwhe, so that
#   PYTHONPATH=build/python /usr/bin/python3 -c "import rwhe"
# works; `cmake --install` puts it in <prefix>/lib/python3.X/dist-packages/rwhe
# (on sys.path of Debian's python for the /usr/local prefix), with an RPATH
# that finds the installed librwhe*.so. tests/python has its pytest suite.

# Debian's interpreter, which has numpy (python3-numpy) and pytest
# (python3-pytest): a python3 found first on PATH may be another one (a
# pyenv's, a venv's) without them, and an extension built for one Python
# does not load into another. -DPython3_EXECUTABLE=... chooses another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH
      "Python interpreter the rwhe module is built for (default: Debian's /usr/bin/python3)")
endif()
# pip install . (pyproject.toml, scikit-build-core) configures with
# -DRWHE_WHEEL=ON: the package and the libraries it loads are installed as
# the wheel's rwhe/ (component rwhe_wheel, below), nothing else.
option(RWHE_WHEEL "Install the Python package as a wheel's rwhe/ (pip install ., pyproject.toml)" OFF)
# Found before pybind11, so that pybind11 uses FindPython3's result.
find_package(Python3 3.7 COMPONENTS Interpreter Development.Module)
if(RWHE_WHEEL AND Python3_Interpreter_FOUND)
  # The build requirement's pybind11 (pyproject.toml: >= 2.12, numpy 2's
  # ABI) rather than Debian's 2.10 in /usr/lib/cmake; found again at every
  # configure, since pip's isolated build environment is new each time.
  execute_process(COMMAND ${Python3_EXECUTABLE} -m pybind11 --cmakedir
                  OUTPUT_VARIABLE rwhe_pybind11_dir OUTPUT_STRIP_TRAILING_WHITESPACE
                  RESULT_VARIABLE rwhe_pybind11_code ERROR_QUIET)
  if(rwhe_pybind11_code EQUAL 0 AND EXISTS "${rwhe_pybind11_dir}")
    set(pybind11_DIR "${rwhe_pybind11_dir}" CACHE PATH "pybind11's CMake folder" FORCE)
  endif()
endif()
find_package(pybind11 2.6 CONFIG)  # pybind11-dev
if(pybind11_FOUND)
  message(STATUS "rwhe python module: pybind11 ${pybind11_VERSION} (${pybind11_DIR}), "
                 "Python ${Python3_VERSION} (${Python3_EXECUTABLE})")
endif()
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(FATAL_ERROR "The Python module rwhe needs python3-dev and pybind11-dev (tools/setup.sh "
          "installs them; Python3_EXECUTABLE: ${Python3_EXECUTABLE}); -DRWHE_PYTHON=OFF builds "
          "without it")
endif()

set(RWHE_PYTHON_INSTALL_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages" CACHE STRING
    "Where the rwhe package is installed, relative to the prefix")

set(rwhe_python_dir ${CMAKE_BINARY_DIR}/python/rwhe)
pybind11_add_module(rwhe_python MODULE NO_EXTRAS rwhe_module.cc py_args.cc py_convert.cc
                    py_watch.cc py_calibrate.cc py_poses.cc py_plan.cc)
# The plugins library as an outside program links it (tests/consumer): its
# interface source keeps it needed, and its registrars fill the registries
# when the module loads.
target_link_libraries(rwhe_python PRIVATE rwhe::core rwhe::plugins rwhe::report rwhe::sim
                      nlohmann_json::nlohmann_json)  # rwhe/calibration_json.h
rwhe_warnings(rwhe_python)
# The installed module in <prefix>/<python dir>/rwhe finds <prefix>/<libdir>.
file(RELATIVE_PATH rwhe_python_to_lib "/prefix/${RWHE_PYTHON_INSTALL_DIR}/rwhe"
     "/prefix/${CMAKE_INSTALL_LIBDIR}")
string(REGEX REPLACE "/$" "" rwhe_python_to_lib "${rwhe_python_to_lib}")
set(rwhe_python_rpath "$ORIGIN/${rwhe_python_to_lib}")
if(RWHE_WHEEL)
  set(rwhe_python_rpath "$ORIGIN/lib")  # the wheel's rwhe/lib
endif()
set_target_properties(rwhe_python PROPERTIES
  OUTPUT_NAME _rwhe
  LIBRARY_OUTPUT_DIRECTORY ${rwhe_python_dir}
  INSTALL_RPATH "${rwhe_python_rpath}")

# The package's pure-Python part, copied beside the extension when it changes.
# _rwhe.pyi types the extension's functions; py.typed (PEP 561) tells type
# checkers that the package carries its types.
set(rwhe_python_sources rwhe/__init__.py rwhe/_rwhe.pyi rwhe/py.typed)
set(rwhe_python_copies)
foreach(f ${rwhe_python_sources})
  add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/python/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${f} ${CMAKE_BINARY_DIR}/python/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${f}
    COMMENT "Copying python/${f}")
  list(APPEND rwhe_python_copies ${CMAKE_BINARY_DIR}/python/${f})
endforeach()
add_custom_target(rwhe_python_files ALL DEPENDS ${rwhe_python_copies})
add_dependencies(rwhe_python rwhe_python_files)

if(NOT RWHE_WHEEL)
  install(TARGETS rwhe_python LIBRARY DESTINATION ${RWHE_PYTHON_INSTALL_DIR}/rwhe)
  install(FILES ${rwhe_python_sources} DESTINATION ${RWHE_PYTHON_INSTALL_DIR}/rwhe)
  return()
endif()

# The wheel (scikit-build-core installs component rwhe_wheel into the wheel's
# root, site-packages once installed):
#   rwhe/                   the package, the extension (RPATH $ORIGIN/lib)
#   rwhe/lib/               librwhe, librwhe_plugins, librwhe_report (RPATH $ORIGIN)
#   rwhe/lib/rwhe/          librwhe_solvers_visp.so: visp.handeye's module, which
#                           visp_loader.cc finds in rwhe/ beside the loaded librwhe
# A wheel holds no symlinks: the libraries get plain names (librwhe.so, its
# soname too) rather than a versioned file and two links to it.
install(TARGETS rwhe_python LIBRARY DESTINATION rwhe COMPONENT rwhe_wheel)
install(FILES ${rwhe_python_sources} DESTINATION rwhe COMPONENT rwhe_wheel)
foreach(lib rwhe_core rwhe_plugins rwhe_report rwhe_sim)
  set_property(TARGET ${lib} PROPERTY VERSION)  # no value: unset
  set_property(TARGET ${lib} PROPERTY SOVERSION)
endforeach()
install(TARGETS rwhe_core rwhe_plugins rwhe_report rwhe_sim LIBRARY DESTINATION rwhe/lib
        COMPONENT rwhe_wheel)
install(TARGETS rwhe_solvers_visp_module LIBRARY DESTINATION rwhe/lib/rwhe COMPONENT rwhe_wheel)
