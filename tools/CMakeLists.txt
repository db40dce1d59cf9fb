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
