add_library(rwhe_solvers_visp OBJECT visp_solver.cc)
find_package(GSL REQUIRED)  # gsl_set_error_handler_off: ViSP's SVD must not abort()
target_link_libraries(rwhe_solvers_visp PUBLIC rwhe::core ${VISP_LIBRARIES} GSL::gsl)
target_compile_options(rwhe_solvers_visp PRIVATE -Wall -Wextra)
