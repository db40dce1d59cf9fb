add_library(rwhe_solvers_ceres OBJECT ceres_solvers.cc)
# ceres_costs.h (the cost functors) is visible to the tests' GradientChecker.
target_include_directories(rwhe_solvers_ceres PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rwhe_solvers_ceres PUBLIC rwhe::core Ceres::ceres)
target_compile_options(rwhe_solvers_ceres PRIVATE -Wall -Wextra)
