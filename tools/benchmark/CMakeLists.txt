add_executable(bench_solvers bench_solvers.cc)
target_link_libraries(bench_solvers PRIVATE rwhe::core rwhe_tool_common CLI11::CLI11)
rwhe_link_plugins(bench_solvers)

add_executable(bench_xjunction bench_xjunction.cc)
target_link_libraries(bench_xjunction PRIVATE rwhe::core rwhe_tool_common CLI11::CLI11 opencv_imgcodecs opencv_calib3d)
rwhe_link_plugins(bench_xjunction)

add_executable(bench_pipeline bench_pipeline.cc)
target_link_libraries(bench_pipeline PRIVATE rwhe::core rwhe_tool_common CLI11::CLI11
                      nlohmann_json::nlohmann_json ${OpenCV_LIBS})
target_compile_definitions(bench_pipeline PRIVATE RWHE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_compile_options(bench_pipeline PRIVATE -Wall -Wextra)
