# rwhe_core is a shared library so that solver plugins loaded at run time
# (calibrate --plugin FILE.so) register into the same registries.
add_library(rwhe_core SHARED
  src/rigid.cc
  src/problem.cc
  src/registry.cc
  src/dataset.cc
  src/metrics.cc
  src/pipeline.cc
  src/synthetic.cc
)
add_library(rwhe::core ALIAS rwhe_core)
target_include_directories(rwhe_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_compile_features(rwhe_core PUBLIC cxx_std_17)
target_link_libraries(rwhe_core
  PUBLIC Eigen3::Eigen opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_calib3d yaml-cpp)
target_compile_options(rwhe_core PRIVATE -Wall -Wextra)
