rwhe_add_plugin(rwhe_detector_apriltag SOURCES apriltag_detector.cc LIBS opencv_core opencv_imgproc
                apriltag::apriltag apriltag::apriltag-utils)
