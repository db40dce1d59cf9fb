# ctest driver of the consumer test: cmake -DBUILD_DIR=<rwhe build>
# -DSOURCE_DIR=<this folder> -DWORK_DIR=<scratch, in the build tree> -P
# run_consumer.cmake. Installs the build into WORK_DIR/prefix, configures and
# builds tests/consumer against that prefix alone, runs it and the installed
# calibrate. Each step's failure ends the test with its output.
foreach(var BUILD_DIR SOURCE_DIR WORK_DIR)
  if(NOT ${var})
    message(FATAL_ERROR "run_consumer.cmake: -D${var}=... is required")
  endif()
endforeach()
file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")

function(step name)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT code EQUAL 0)
    message(FATAL_ERROR "consumer test: ${name} failed (${code}):\n${out}\n${err}")
  endif()
  set(step_out "${out}" PARENT_SCOPE)
endfunction()

step("install" ${CMAKE_COMMAND} --install "${BUILD_DIR}" --prefix "${prefix}")
foreach(f lib/cmake/rwhe/rwheConfig.cmake include/rwhe/pipeline.h include/rwhe/plugins.h
          bin/calibrate bin/make_dataset bin/make_board bin/study bin/detect bin/reproduce)
  if(NOT EXISTS "${prefix}/${f}")
    message(FATAL_ERROR "consumer test: ${f} is not installed in ${prefix}")
  endif()
endforeach()
step("configure" ${CMAKE_COMMAND} -S "${SOURCE_DIR}" -B "${WORK_DIR}/build" -G Ninja
     -DCMAKE_BUILD_TYPE=Release "-DCMAKE_PREFIX_PATH=${prefix}")
step("build" ${CMAKE_COMMAND} --build "${WORK_DIR}/build")
step("run" "${WORK_DIR}/build/consumer")
message(STATUS "${step_out}")
if(NOT step_out MATCHES "consumer: ok")
  message(FATAL_ERROR "consumer test: the consumer did not say ok:\n${step_out}")
endif()
# The installed tool runs from the prefix (its RPATH finds the installed libraries).
step("installed calibrate" "${prefix}/bin/calibrate" --version)
if(NOT step_out MATCHES "calibrate")
  message(FATAL_ERROR "consumer test: installed calibrate --version said:\n${step_out}")
endif()
file(REMOVE_RECURSE "${WORK_DIR}")
