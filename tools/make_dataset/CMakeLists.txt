# The renderer and the generator are a library of their own so that the tests
# (tests/render_test.cc, tests/simulator_test.cc) can use them. The renderer
# draws ChArUco markers and AprilTags from OpenCV's and the AprilTag library's
# own code tables, so it links both (in render.cc only). The generator's check
# runs the project's detectors: executables that use it link the plugins.
add_library(rwhe_render STATIC render.cc simulator.cc)
target_include_directories(rwhe_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rwhe_render PUBLIC rwhe::core opencv_core
                      PRIVATE opencv_imgproc opencv_imgcodecs opencv_calib3d opencv_aruco
                              apriltag::apriltag apriltag::apriltag-utils)
target_compile_options(rwhe_render PRIVATE -Wall -Wextra)

add_executable(make_dataset make_dataset.cc)
target_link_libraries(make_dataset PRIVATE rwhe_render rwhe::core rwhe_tool_common CLI11::CLI11)
target_compile_options(make_dataset PRIVATE -Wall -Wextra)
rwhe_link_plugins(make_dataset)
