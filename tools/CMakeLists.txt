# The tools' own files (a command line, its checks and the output: CLI11,
# nlohmann::json, text) compile at -O1 in Release: the numeric work is in the
# libraries and plugins, at -O3, and -O1 takes about 40% less CPU to compile
# these files (calibrate.cc 21 -> 13 s), half the tools-only build's time
# being the tools' files. GCC keeps IEEE arithmetic at every level (no
# -ffast-math), so the numbers they print do not change. The benchmarks,
# which time code of their own, keep -O3 (tools/benchmark).
set(RWHE_TOOL_FLAGS $<$<CONFIG:Release>:-O1>)

# Shared command-line shape of the tools (tools/common/tool_main.h).
add_library(rwhe_tool_common INTERFACE)
target_include_directories(rwhe_tool_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(rwhe_tool_common INTERFACE rwhe::core CLI11::CLI11)

add_subdirectory(calibrate)
add_subdirectory(make_dataset)
add_subdirectory(make_board)
add_subdirectory(plan)
add_subdirectory(reproduce)
# The benchmarks against the stock pipeline and of each stage (README, Speed).
option(RWHE_BUILD_BENCHMARKS "Build tools/benchmark" ON)
if(RWHE_BUILD_BENCHMARKS)
  add_subdirectory(benchmark)
endif()
add_subdirectory(detect)
add_subdirectory(study)
add_subdirectory(bag2dataset)
