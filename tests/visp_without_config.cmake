# ViSP found without its package config (cmake/visp_core_vision.cmake), as
# on a machine with libvisp-core-dev and libvisp-vision-dev alone (what
# tools/setup.sh installs): configures the project in WORK_DIR with
# find_package(VISP) disabled, then compiles visp.handeye's two sources
#   cmake -DSOURCE_DIR=... -DWORK_DIR=... -P tests/visp_without_config.cmake
file(REMOVE_RECURSE "${WORK_DIR}")
find_program(ccache_program ccache)
set(launcher)
if(ccache_program)
  set(launcher -DCMAKE_CXX_COMPILER_LAUNCHER=${ccache_program})
endif()
execute_process(
  COMMAND ${CMAKE_COMMAND} -S "${SOURCE_DIR}" -B "${WORK_DIR}" -G Ninja -DCMAKE_BUILD_TYPE=Release
          -DCMAKE_DISABLE_FIND_PACKAGE_VISP=ON -DRWHE_BUILD_TESTS=OFF -DRWHE_PYTHON=OFF
          -DRWHE_BUILD_BENCHMARKS=OFF ${launcher}
  OUTPUT_VARIABLE out ERROR_VARIABLE err RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "configure without ViSP's config failed:\n${out}\n${err}")
endif()
if(NOT out MATCHES "ViSP 3\\.5\\.[0-9]+: core and vision modules")
  message(FATAL_ERROR "the configure did not take cmake/visp_core_vision.cmake:\n${out}")
endif()
set(objects plugins/solvers/visp/CMakeFiles/rwhe_solvers_visp_module.dir/visp_solver.cc.o
            plugins/solvers/visp/CMakeFiles/rwhe_solvers_visp_module.dir/visp_vvs.cc.o)
execute_process(COMMAND ${CMAKE_COMMAND} --build "${WORK_DIR}" --target ${objects}
                OUTPUT_VARIABLE out ERROR_VARIABLE err RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "visp.handeye's sources do not compile without ViSP's config:\n${out}\n${err}")
endif()
message(STATUS "ViSP without its config: configured, visp.handeye's sources compiled")
