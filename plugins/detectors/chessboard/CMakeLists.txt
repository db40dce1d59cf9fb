add_library(rwhe_detector_chessboard OBJECT chessboard_detector.cc xjunction.cc)
target_link_libraries(rwhe_detector_chessboard PUBLIC rwhe::core opencv_core opencv_imgproc opencv_calib3d)
target_compile_options(rwhe_detector_chessboard PRIVATE -Wall -Wextra)
# xjunction.h (the corner model fit) is visible to the tests.
target_include_directories(rwhe_detector_chessboard PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
