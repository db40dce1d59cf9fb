rwhe_add_plugin(rwhe_solvers_ceres SOURCES ceres_solvers.cc ceres_costs.cc ceres_fold_steps.cc ceres_rp1_ml.cc ceres_rz.cc ceres_uncertainty.cc LIBS Ceres::ceres)
# ceres_costs.h (the cost functors) is visible to the tests' GradientChecker.
target_include_directories(rwhe_solvers_ceres PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
