rwhe_add_plugin(rwhe_detector_apriltag SOURCES apriltag_detector.cc LIBS rwhe_detector_frontend opencv_core opencv_imgproc
                apriltag::apriltag apriltag::apriltag-utils)
