# The renderer is a library of its own so that tests/render_test.cc can use it.
add_library(rwhe_render STATIC render.cc)
target_include_directories(rwhe_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rwhe_render PUBLIC rwhe::core opencv_core PRIVATE opencv_imgproc)
target_compile_options(rwhe_render PRIVATE -Wall -Wextra)

add_executable(make_dataset make_dataset.cc)
target_link_libraries(make_dataset PRIVATE rwhe_render rwhe::core opencv_imgproc opencv_imgcodecs
                      opencv_calib3d CLI11::CLI11)
target_compile_options(make_dataset PRIVATE -Wall -Wextra)
