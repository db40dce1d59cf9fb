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
# Found before pybind11, so that pybind11 uses FindPython3's result.
find_package(Python3 3.7 COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG)  # pybind11-dev
if(NOT Python3_FOUND OR NOT pybind11_FOUND)
  message(FATAL_ERROR "The Python module rwhe needs python3-dev and pybind11-dev (tools/setup.sh "
          "installs them; Python3_EXECUTABLE: ${Python3_EXECUTABLE}); -DRWHE_PYTHON=OFF builds "
          "without it")
endif()

set(RWHE_PYTHON_INSTALL_DIR
    "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages" CACHE STRING
    "Where the rwhe package is installed, relative to the prefix")

set(rwhe_python_dir ${CMAKE_BINARY_DIR}/python/rwhe)
pybind11_add_module(rwhe_python MODULE NO_EXTRAS rwhe_module.cc)
# The plugins library as an outside program links it (tests/consumer): its
# interface source keeps it needed, and its registrars fill the registries
# when the module loads.
target_link_libraries(rwhe_python PRIVATE rwhe::core rwhe::plugins rwhe::report)
rwhe_warnings(rwhe_python)
# The installed module in <prefix>/<python dir>/rwhe finds <prefix>/<libdir>.
file(RELATIVE_PATH rwhe_python_to_lib "/prefix/${RWHE_PYTHON_INSTALL_DIR}/rwhe"
     "/prefix/${CMAKE_INSTALL_LIBDIR}")
string(REGEX REPLACE "/$" "" rwhe_python_to_lib "${rwhe_python_to_lib}")
set_target_properties(rwhe_python PROPERTIES
  OUTPUT_NAME _rwhe
  LIBRARY_OUTPUT_DIRECTORY ${rwhe_python_dir}
  INSTALL_RPATH "$ORIGIN/${rwhe_python_to_lib}")

# The package's pure-Python part, copied beside the extension when it changes.
set(rwhe_python_sources rwhe/__init__.py)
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

install(TARGETS rwhe_python LIBRARY DESTINATION ${RWHE_PYTHON_INSTALL_DIR}/rwhe)
install(FILES ${rwhe_python_sources} DESTINATION ${RWHE_PYTHON_INSTALL_DIR}/rwhe)
