cmake_minimum_required(VERSION 3.24)
project(rwhe VERSION 0.1.0 LANGUAGES CXX)

# Release by default; binaries in build/bin.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
# Installed binaries find the installed libraries beside them: the tools in
# bin/ look in ../lib, the plugins library in its own folder.
include(GNUInstallDirs)
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}" "$ORIGIN")
set(CMAKE_CXX_EXTENSIONS OFF)

# libFuzzer targets of the parsers alone (clang): tests/fuzz/run_fuzz.sh.
option(RWHE_FUZZ "Build only the parsers' libFuzzer targets (tests/fuzz, clang)" OFF)
if(RWHE_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()

option(RWHE_BUILD_TESTS "Build the test suite" ON)
option(RWHE_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(RWHE_SANITIZE)
  # Directory-wide, before the add_subdirectory()s: every target below gets it
  # (core, sim, plugins, the tools, the tests and the MODULE test plugin).
  # tools/ci_sanitize.sh builds and runs the suite with it (tests/sanitizers/).
  set(RWHE_SANITIZE_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer
      -fno-sanitize-recover=undefined)
  add_compile_options(${RWHE_SANITIZE_FLAGS})
  add_link_options(${RWHE_SANITIZE_FLAGS})
  # Eigen 3.4 falls back to its own aligned malloc (an offset byte before each
  # block) when __SANITIZE_ADDRESS__ is defined, while Debian's libceres,
  # built without ASan, allocates with plain malloc: a matrix that libceres
  # allocates and our code frees (ceres::GradientChecker::ProbeResults) is then
  # freed at the wrong address, a heap-buffer-overflow report in
  # handmade_aligned_free. glibc's and ASan's malloc both return 16-byte
  # aligned blocks on x86-64 (Eigen's own assumption without ASan), so keep
  # one allocator on both sides of the boundary.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

# Dependencies: Debian 12 packages only (see README).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d aruco)  # aruco: libopencv-contrib-dev
# ViSP: its package config (libvisp-dev, every ViSP module) or, where only
# the two modules rwhe links are installed (libvisp-core-dev and
# libvisp-vision-dev, as tools/setup.sh installs them), cmake/visp_core_vision.cmake.
find_package(VISP QUIET COMPONENTS visp_core visp_vision)
if(NOT VISP_FOUND)
  include(cmake/visp_core_vision.cmake)
endif()
find_package(Ceres 2.1 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(tinyxml2 REQUIRED)  # libtinyxml2-dev: imports tinyxml2::tinyxml2 (ViSP camera XML)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)  # GCC's libgomp: the study's trials in parallel
# libapriltag-dev: its config imports apriltag::apriltag and apriltag::apriltag-utils
# (image_u8_destroy and friends live in the latter).
find_package(apriltag 3 REQUIRED)
find_package(ZLIB REQUIRED)  # zlib1g-dev: crc32 for the PNG written by make_board

# The project's targets are declared through these helpers (STYLE.md,
# point 9): one warning set for every target, the tests and the benchmarks
# included.
set(RWHE_WARNINGS -Wall -Wextra)
function(rwhe_warnings target)
  target_compile_options(${target} PRIVATE ${RWHE_WARNINGS})
endfunction()
# rwhe_add_plugin(NAME SOURCES s... [LIBS l...]): a built-in plugin, an
# OBJECT library on rwhe::core whose registrars join every program that
# links it (plugins/CMakeLists.txt lists them in RWHE_PLUGIN_TARGETS).
function(rwhe_add_plugin name)
  cmake_parse_arguments(arg "" "" "SOURCES;LIBS" ${ARGN})
  add_library(${name} OBJECT ${arg_SOURCES})
  target_link_libraries(${name} PUBLIC rwhe::core ${arg_LIBS})
  rwhe_warnings(${name})
endfunction()
# rwhe_add_tool(NAME SOURCES s... [LIBS l...] [PLUGINS]): a program of
# tools/ on rwhe::core and the tools' command-line helpers (tools/common);
# PLUGINS links every built-in solver and detector.
function(rwhe_add_tool name)
  cmake_parse_arguments(arg "PLUGINS" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${arg_SOURCES})
  target_link_libraries(${name} PRIVATE rwhe::core rwhe_tool_common ${arg_LIBS})
  # RWHE_TOOL_FLAGS (tools/CMakeLists.txt): the tools' own files, their
  # command line and output, optimised less than the libraries they call.
  target_compile_options(${name} PRIVATE ${RWHE_TOOL_FLAGS})
  if(arg_PLUGINS)
    rwhe_link_plugins(${name})
  endif()
  rwhe_warnings(${name})
endfunction()

# The libraries and plugins compiled as unity builds (CMake joins up to 8
# of a target's sources into one file): the headers they share (Eigen,
# OpenCV, Ceres, the cost functors) are parsed, and their templates
# instantiated, once a batch. Cold, on 2 cores: rwhe_core 215 -> 129 s of
# CPU as one unit, the Ceres plugin 78 -> 56 s (README, Speed, the build).
# The tools (one or two files each), the tests and the module stay one file
# a unit. Off by default: a unity file includes its sources by absolute
# path, so ccache cannot share its objects with a clone in another folder
# (CI's), and a change to one source recompiles its whole batch.
# tools/setup.sh turns it on for README command 1's first, cold build.
option(RWHE_UNITY_BUILD "Compile the libraries and plugins as unity builds (faster cold builds)" OFF)
set(CMAKE_UNITY_BUILD ${RWHE_UNITY_BUILD})
add_subdirectory(core)
add_subdirectory(plugins)
set(CMAKE_UNITY_BUILD OFF)
add_subdirectory(tools)
# The Python package rwhe (pybind11, core/python; installed with the rest).
# Off under RWHE_SANITIZE: an ASan-instrumented extension cannot be loaded
# into an uninstrumented python.
include(CMakeDependentOption)
cmake_dependent_option(RWHE_PYTHON "Build the Python module rwhe (pybind11-dev, python3-dev)" ON
                       "NOT RWHE_SANITIZE" OFF)
if(RWHE_PYTHON)
  add_subdirectory(core/python)
endif()

# Installable (cmake --install build --prefix P): the libraries, the headers,
# the tools, and a package config with which find_package(rwhe) gives
# rwhe::core, rwhe::plugins (every built-in method and detector), rwhe::sim
# and rwhe::report. tests/consumer builds a project outside the tree against it.
include(CMakePackageConfigHelpers)
install(TARGETS rwhe_core rwhe_sim rwhe_report rwhe_plugins EXPORT rwheTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS calibrate detect make_dataset make_board study reproduce
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY core/include/rwhe DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT rwheTargets NAMESPACE rwhe:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rwhe)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/rwheConfig.cmake.in [=[
@PACKAGE_INIT@
include(CMakeFindDependencyMacro)
find_dependency(Eigen3 NO_MODULE)
find_dependency(OpenCV COMPONENTS core)
include("${CMAKE_CURRENT_LIST_DIR}/rwheTargets.cmake")
]=])
configure_package_config_file(${CMAKE_CURRENT_BINARY_DIR}/rwheConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/rwheConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rwhe)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/rwheConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/rwheConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/rwheConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/rwhe)

if(RWHE_BUILD_TESTS)
  find_package(Catch2 2 REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
