add_executable(study study.cc study_output.cc)
target_link_libraries(study PRIVATE rwhe::core rwhe::report rwhe_tool_common CLI11::CLI11 nlohmann_json::nlohmann_json
                      OpenMP::OpenMP_CXX)
target_compile_options(study PRIVATE -Wall -Wextra)
rwhe_link_plugins(study)
