# libFuzzer targets for the four parsers of user files (RWHE_FUZZ=ON; clang
# only, see run_fuzz.sh). A build of its own: the top-level CMakeLists.txt
# adds this folder and nothing else, so that neither GCC's OpenMP (which
# clang here cannot use) nor the solvers are needed. The targets compile
# the parsers' real sources (core/src) with the sanitizers:
#   fuzz_manifest     LoadDataset        fuzz_pose_file    ReadPoseFile (every format)
#   fuzz_board_file   LoadBoardFile      fuzz_camera_file  ReadCameraFile
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "RWHE_FUZZ needs clang (libFuzzer): CC=clang CXX=clang++ cmake -S . "
                      "-B build-fuzz -DRWHE_FUZZ=ON, or tests/fuzz/run_fuzz.sh")
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs)
find_package(yaml-cpp REQUIRED)
find_package(tinyxml2 REQUIRED)

set(RWHE_FUZZ_SANITIZERS address,undefined)
set(RWHE_FUZZ_COMPILE -g -O1 -fno-omit-frame-pointer -fno-sanitize-recover=all -Wall -Wextra)
set(core ${PROJECT_SOURCE_DIR}/core)
add_library(rwhe_fuzz_parsers STATIC
  ${core}/src/dataset.cc
  ${core}/src/board.cc
  ${core}/src/board_file.cc
  ${core}/src/manifest_reader.cc
  ${core}/src/pose_format.cc
  ${core}/src/camera_file.cc
  ${core}/src/camera_format.cc
  ${core}/src/camera_opencv.cc
  ${core}/src/camera_ros.cc
  ${core}/src/camera_visp.cc
  ${core}/src/yaml_keys.cc
  ${core}/src/rigid.cc
  ${core}/src/camera.cc
  ${core}/src/output_file.cc)  # dataset.cc's writers: WriteFileAtomically
target_include_directories(rwhe_fuzz_parsers PUBLIC ${core}/include PRIVATE ${core}/src)
target_compile_options(rwhe_fuzz_parsers PUBLIC ${RWHE_FUZZ_COMPILE}
                       -fsanitize=fuzzer-no-link,${RWHE_FUZZ_SANITIZERS})
target_link_libraries(rwhe_fuzz_parsers PUBLIC Eigen3::Eigen opencv_core yaml-cpp
                      tinyxml2::tinyxml2)

foreach(target fuzz_manifest fuzz_pose_file fuzz_board_file fuzz_camera_file)
  add_executable(${target} ${target}.cc)
  target_link_libraries(${target} PRIVATE rwhe_fuzz_parsers)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,${RWHE_FUZZ_SANITIZERS})
endforeach()
