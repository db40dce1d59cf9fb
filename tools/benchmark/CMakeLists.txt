add_executable(bench_solvers bench_solvers.cc)
target_link_libraries(bench_solvers PRIVATE rwhe::core rwhe_tool_common CLI11::CLI11)
rwhe_link_plugins(bench_solvers)
