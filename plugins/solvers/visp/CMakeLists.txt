add_library(rwhe_solvers_visp OBJECT visp_solver.cc)
target_link_libraries(rwhe_solvers_visp PUBLIC rwhe::core ${VISP_LIBRARIES})
target_compile_options(rwhe_solvers_visp PRIVATE -Wall -Wextra)
