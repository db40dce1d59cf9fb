find_package(GSL REQUIRED)  # gsl_set_error_handler_off: ViSP's SVD must not abort()
rwhe_add_plugin(rwhe_solvers_visp SOURCES visp_solver.cc LIBS ${VISP_LIBRARIES} GSL::gsl)
