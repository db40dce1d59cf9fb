# The renderer and the generator are the rwhe::sim library (core/sim); the
# generator's check runs the project's detectors, so the plugins are linked.
add_executable(make_dataset make_dataset.cc)
target_link_libraries(make_dataset PRIVATE rwhe::sim rwhe::core rwhe_tool_common CLI11::CLI11)
target_compile_options(make_dataset PRIVATE -Wall -Wextra)
rwhe_link_plugins(make_dataset)
