add_library(rwhe_solvers_rwhe OBJECT rwhe_closed_forms.cc)
target_link_libraries(rwhe_solvers_rwhe PUBLIC rwhe::core)
target_compile_options(rwhe_solvers_rwhe PRIVATE -Wall -Wextra)
