# Every plugin is an OBJECT library whose .cc self-registers; linking the
# objects directly keeps the linker from dropping the registrars.
# closed_form_solver.h: what the closed-form solver plugins share.
add_library(rwhe_solver_common INTERFACE)
target_include_directories(rwhe_solver_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/solvers)
add_subdirectory(solvers/opencv)
add_subdirectory(solvers/visp)
add_subdirectory(solvers/ceres)
add_subdirectory(solvers/rwhe)
add_subdirectory(detectors/frontend)
add_subdirectory(detectors/xjunction)
add_subdirectory(detectors/chessboard)
add_subdirectory(detectors/charuco)
add_subdirectory(detectors/apriltag)

set(RWHE_PLUGIN_TARGETS rwhe_solvers_opencv rwhe_solvers_visp rwhe_solvers_ceres rwhe_solvers_rwhe rwhe_detector_chessboard
    rwhe_detector_charuco rwhe_detector_apriltag rwhe_xjunction
    CACHE INTERNAL "built-in plugins")

# rwhe_link_plugins(target): link every built-in plugin into an executable.
function(rwhe_link_plugins target)
  foreach(p ${RWHE_PLUGIN_TARGETS})
    target_link_libraries(${target} PRIVATE ${p})
  endforeach()
  # visp.handeye's module, loaded at run time (solvers/visp): built with any
  # program that can run it (linking the loader's objects does not order it).
  add_dependencies(${target} rwhe_solvers_visp_module)
endfunction()

# rwhe::plugins, for programs outside the tree: the same objects in one shared
# library (the tools link the objects themselves, above). A program linking
# it also compiles link_builtin_plugins.cc, whose reference to the library
# keeps it needed under --as-needed: its registrars run when it loads.
add_library(rwhe_plugins SHARED builtin_plugins.cc)
add_library(rwhe::plugins ALIAS rwhe_plugins)
target_link_libraries(rwhe_plugins PUBLIC rwhe::core PRIVATE ${RWHE_PLUGIN_TARGETS})
add_dependencies(rwhe_plugins rwhe_solvers_visp_module)
target_sources(rwhe_plugins INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/link_builtin_plugins.cc>
  $<INSTALL_INTERFACE:$<INSTALL_PREFIX>/${CMAKE_INSTALL_DATADIR}/rwhe/link_builtin_plugins.cc>)
install(FILES link_builtin_plugins.cc DESTINATION ${CMAKE_INSTALL_DATADIR}/rwhe)
set_target_properties(rwhe_plugins PROPERTIES OUTPUT_NAME rwhe_plugins EXPORT_NAME plugins
                      VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
rwhe_warnings(rwhe_plugins)
