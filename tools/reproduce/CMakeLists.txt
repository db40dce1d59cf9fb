add_executable(reproduce reproduce.cc)
target_link_libraries(reproduce PRIVATE rwhe::core rwhe_tool_common CLI11::CLI11 nlohmann_json::nlohmann_json)
rwhe_link_plugins(reproduce)
