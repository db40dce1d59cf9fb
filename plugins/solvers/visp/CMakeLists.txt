find_package(GSL REQUIRED)  # gsl_set_error_handler_off: ViSP's SVD must not abort()
# visp.handeye's solver is a shared module (lib/rwhe/librwhe_solvers_visp.so)
# loaded on first use by the registered factory (visp_loader.cc): ViSP's
# vision library brings about 110 shared libraries of its own (its I/O and
# video back-ends) that every other run would load and relocate for nothing,
# about 0.1 s of CPU at each start-up.
add_library(rwhe_solvers_visp_module MODULE visp_solver.cc visp_vvs.cc)
target_link_libraries(rwhe_solvers_visp_module PRIVATE rwhe::core ${VISP_LIBRARIES} GSL::gsl)
set_target_properties(rwhe_solvers_visp_module PROPERTIES OUTPUT_NAME rwhe_solvers_visp
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_LIBRARY_OUTPUT_DIRECTORY}/rwhe)
rwhe_warnings(rwhe_solvers_visp_module)
install(TARGETS rwhe_solvers_visp_module LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/rwhe)

rwhe_add_plugin(rwhe_solvers_visp SOURCES visp_loader.cc LIBS ${CMAKE_DL_LIBS})
# Whatever links the loader builds the module too (rwhe_link_plugins, rwhe_plugins).
