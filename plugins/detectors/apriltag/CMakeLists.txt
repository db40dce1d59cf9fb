add_library(rwhe_detector_apriltag OBJECT apriltag_detector.cc)
target_link_libraries(rwhe_detector_apriltag PUBLIC rwhe::core opencv_core opencv_imgproc
                      apriltag::apriltag apriltag::apriltag-utils)
target_compile_options(rwhe_detector_apriltag PRIVATE -Wall -Wextra)
