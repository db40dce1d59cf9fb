# ViSP's core and vision modules without ViSP's CMake package config.
#
# Debian ships VISPConfig.cmake in libvisp-dev, a metapackage that depends on
# every module's -dev package: Coin, Ogre, X11, the video back-ends, 185
# packages more than the two modules rwhe links (visp.handeye needs
# vpHandEyeCalibration of visp_vision, and visp_core). tools/setup.sh
# installs libvisp-core-dev and libvisp-vision-dev alone; this file then
# makes the targets visp_core and visp_vision that VISPConfig.cmake would
# have made, and applies the two global settings that VISPConfig.cmake
# applies to the project that finds it (ViSP 3.5, "Propagate ... if enabled
# during ViSP build"): C++17 and -fopenmp -fPIC in CMAKE_CXX_FLAGS, so every
# object compiles with the same flags either way.
# Included by CMakeLists.txt when find_package(VISP) finds no config.

find_path(RWHE_VISP_INCLUDE_DIR visp3/vision/vpHandEyeCalibration.h)
find_library(RWHE_VISP_CORE_LIBRARY NAMES visp_core)
find_library(RWHE_VISP_VISION_LIBRARY NAMES visp_vision)
if(NOT RWHE_VISP_INCLUDE_DIR OR NOT RWHE_VISP_CORE_LIBRARY OR NOT RWHE_VISP_VISION_LIBRARY)
  message(FATAL_ERROR
    "ViSP 3.5 not found: neither its CMake config (libvisp-dev) nor its core and vision "
    "modules (headers visp3/vision/vpHandEyeCalibration.h, libvisp_core.so, libvisp_vision.so). "
    "Install them with: sudo apt-get install libvisp-core-dev libvisp-vision-dev (tools/setup.sh does)")
endif()
file(STRINGS "${RWHE_VISP_INCLUDE_DIR}/visp3/core/vpConfig.h" rwhe_visp_version_line
     REGEX "^#define VISP_VERSION_(MAJOR|MINOR|PATCH)")
string(REGEX REPLACE ".*MAJOR ([0-9]+).*MINOR ([0-9]+).*PATCH ([0-9]+).*" "\\1.\\2.\\3"
       VISP_VERSION "${rwhe_visp_version_line}")
message(STATUS "ViSP ${VISP_VERSION}: core and vision modules (${RWHE_VISP_VISION_LIBRARY}), no CMake config")

add_library(visp_core SHARED IMPORTED)
set_target_properties(visp_core PROPERTIES
  IMPORTED_LOCATION "${RWHE_VISP_CORE_LIBRARY}"
  INTERFACE_INCLUDE_DIRECTORIES "${RWHE_VISP_INCLUDE_DIR};${OpenCV_INCLUDE_DIRS}"
  INTERFACE_LINK_LIBRARIES "Eigen3::Eigen")
add_library(visp_vision SHARED IMPORTED)
set_target_properties(visp_vision PROPERTIES
  IMPORTED_LOCATION "${RWHE_VISP_VISION_LIBRARY}"
  INTERFACE_LINK_LIBRARIES visp_core)
set(VISP_LIBRARIES visp_core visp_vision)
set(VISP_INCLUDE_DIRS "${RWHE_VISP_INCLUDE_DIR}")
set(VISP_FOUND TRUE)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED FALSE)
set(CMAKE_CXX_FLAGS "${CMAKE_CXX_FLAGS} -fopenmp -fPIC")
