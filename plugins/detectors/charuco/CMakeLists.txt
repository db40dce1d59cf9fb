add_library(rwhe_detector_charuco OBJECT charuco_detector.cc)
target_link_libraries(rwhe_detector_charuco PUBLIC rwhe::core rwhe_xjunction opencv_core opencv_imgproc opencv_aruco)
target_compile_options(rwhe_detector_charuco PRIVATE -Wall -Wextra)
