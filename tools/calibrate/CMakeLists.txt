add_executable(calibrate calibrate.cc calibrate_output.cc)
target_link_libraries(calibrate PRIVATE rwhe::core rwhe::report rwhe_tool_common CLI11::CLI11 nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
rwhe_link_plugins(calibrate)
target_compile_options(calibrate PRIVATE -Wall -Wextra)
