add_executable(detect detect.cc)
target_link_libraries(detect PRIVATE rwhe::core rwhe_tool_common opencv_imgproc opencv_imgcodecs CLI11::CLI11
                      nlohmann_json::nlohmann_json)
target_compile_options(detect PRIVATE -Wall -Wextra)
rwhe_link_plugins(detect)
