add_library(rwhe_solvers_opencv OBJECT opencv_solvers.cc)
target_link_libraries(rwhe_solvers_opencv PUBLIC rwhe::core opencv_core opencv_calib3d)
target_compile_options(rwhe_solvers_opencv PRIVATE -Wall -Wextra)
