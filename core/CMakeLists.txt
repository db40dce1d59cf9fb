# rwhe_core is a shared library so that solver plugins loaded at run time
# (calibrate --plugin FILE.so) register into the same registries.
add_library(rwhe_core SHARED
  src/rigid.cc
  src/linalg.cc
  src/camera.cc
  src/camera_file.cc
  src/camera_format.cc
  src/camera_opencv.cc
  src/camera_ros.cc
  src/camera_visp.cc
  src/problem.cc
  src/registry.cc
  src/board.cc
  src/board_file.cc
  src/manifest_reader.cc
  src/dataset.cc
  src/pose_format.cc
  src/yaml_keys.cc
  src/image_file.cc
  src/metrics.cc
  src/pipeline.cc
  src/prepare.cc
  src/solve.cc
  src/detect_views.cc
  src/board_check.cc
  src/intrinsics.cc
  src/known_camera.cc
  src/raw_corners.cc
  src/view_pose.cc
  src/zhang_fit.cc
  src/pose_refine.cc
  src/consistency.cc
  src/diagnosis.cc
  src/motion_check.cc
  src/detector_select.cc
  src/noise.cc
  src/arm.cc
  src/study.cc
  src/holdout.cc
  src/outliers.cc
  src/recommend.cc
  src/verdict.cc
  src/pose_advice.cc
  src/output_file.cc
  src/version.cc
  src/ros_export.cc
  src/calibration.cc
  src/calibration_json.cc
  src/calibration_settings.cc
  src/method_list.cc
  src/cancel.cc
)
add_library(rwhe::core ALIAS rwhe_core)
target_include_directories(rwhe_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_compile_features(rwhe_core PUBLIC cxx_std_17)
target_compile_definitions(rwhe_core PRIVATE RWHE_VERSION_STRING="${PROJECT_VERSION}")
target_link_libraries(rwhe_core
  PUBLIC Eigen3::Eigen opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_calib3d yaml-cpp tinyxml2::tinyxml2
          nlohmann_json::nlohmann_json  # calibration_json.cc (its header: the users' own)
          OpenMP::OpenMP_CXX  # study.cc runs trials, holdout.cc folds in parallel
          ${CMAKE_DL_LIBS})  # registry.cc: LoadPlugin
set_target_properties(rwhe_core PROPERTIES OUTPUT_NAME rwhe EXPORT_NAME core VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
rwhe_warnings(rwhe_core)

# rwhe::sim: scenes with a known answer (sim/synthetic.cc), the ray-cast
# renderer of the boards (sim/render.cc) and the dataset generator behind
# tools/make_dataset (sim/simulator.cc, the files it writes
# sim/generated_files.cc); headers rwhe/sim/*.h. The renderer
# draws ChArUco markers and AprilTags from OpenCV's and the AprilTag
# library's own code tables, so it links both (in render.cc only). The
# generator's check runs the project's detectors through the registry:
# executables that use it link the plugins (rwhe_link_plugins).
add_library(rwhe_sim SHARED
  sim/synthetic.cc
  sim/render.cc
  sim/simulator.cc
  sim/generated_files.cc
  sim/printable_board.cc
  sim/plan.cc
  sim/plan_predict.cc
  sim/plan_reach.cc
  sim/plan_search.cc
  sim/plan_dataset.cc
)
add_library(rwhe::sim ALIAS rwhe_sim)
target_compile_features(rwhe_sim PUBLIC cxx_std_17)
target_link_libraries(rwhe_sim
  PUBLIC rwhe::core opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs opencv_calib3d opencv_aruco
          apriltag::apriltag apriltag::apriltag-utils
          ZLIB::ZLIB  # printable_board.cc: the PNG pHYs chunk's CRC
          yaml-cpp)  # generated_files.cc: make_dataset's manifest blocks
set_target_properties(rwhe_sim PROPERTIES OUTPUT_NAME rwhe_sim EXPORT_NAME sim
                      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
rwhe_warnings(rwhe_sim)
if(RWHE_SANITIZE)
  # The renderer's per-pixel loop is most of the rendered-view tests' time:
  # optimised as in Release (still instrumented) under the sanitizer build's -O1.
  set_source_files_properties(sim/render.cc PROPERTIES COMPILE_OPTIONS -O2
                              SKIP_UNITY_BUILD_INCLUSION ON)
endif()

# rwhe::report: the HTML report of a calibration (rwhe/report/*.h) and the
# gnuplot back end of every plot (the study's Figure 7 too). Plots need
# gnuplot-nox at run time; images are drawn with OpenCV.
add_library(rwhe_report SHARED
  report/gnuplot.cc
  report/html.cc
  report/view_image.cc
  report/calibration_report.cc
  report/pose_plot.cc
)
add_library(rwhe::report ALIAS rwhe_report)
target_compile_features(rwhe_report PUBLIC cxx_std_17)
target_link_libraries(rwhe_report
  PUBLIC rwhe::core opencv_core
  PRIVATE opencv_imgproc opencv_imgcodecs
          OpenMP::OpenMP_CXX)  # calibration_report.cc draws the views in parallel
set_target_properties(rwhe_report PROPERTIES OUTPUT_NAME rwhe_report EXPORT_NAME report
                      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
rwhe_warnings(rwhe_report)
