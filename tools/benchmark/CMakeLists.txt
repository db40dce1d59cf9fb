# The benchmarks time code of their own (bench_pipeline's stock pipeline):
# optimised as the libraries are, not as the other tools' files (tools/CMakeLists.txt).
set(RWHE_TOOL_FLAGS)
rwhe_add_tool(bench_solvers SOURCES bench_solvers.cc PLUGINS)
rwhe_add_tool(bench_xjunction SOURCES bench_xjunction.cc PLUGINS
              LIBS opencv_imgcodecs opencv_calib3d)
rwhe_add_tool(bench_pipeline SOURCES bench_pipeline.cc
              LIBS nlohmann_json::nlohmann_json ${OpenCV_LIBS})
target_compile_definitions(bench_pipeline PRIVATE RWHE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
rwhe_add_tool(bench_folds SOURCES bench_folds.cc PLUGINS)
target_compile_definitions(bench_folds PRIVATE RWHE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
rwhe_add_tool(bench_plan SOURCES bench_plan.cc PLUGINS LIBS rwhe::sim)
