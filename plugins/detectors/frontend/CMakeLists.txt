# frontend.h: the board and image checks every board frontend starts with.
add_library(rwhe_detector_frontend INTERFACE)
target_include_directories(rwhe_detector_frontend INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
