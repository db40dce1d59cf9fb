add_library(rwhe_solvers_ceres OBJECT ceres_solvers.cc)
target_link_libraries(rwhe_solvers_ceres PUBLIC rwhe::core Ceres::ceres)
target_compile_options(rwhe_solvers_ceres PRIVATE -Wall -Wextra)
