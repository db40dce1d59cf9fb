# Every plugin is an OBJECT library whose .cc self-registers; linking the
# objects directly keeps the linker from dropping the registrars.
add_subdirectory(solvers/opencv)
add_subdirectory(solvers/visp)
add_subdirectory(solvers/ceres)
add_subdirectory(solvers/rwhe)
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
endfunction()
