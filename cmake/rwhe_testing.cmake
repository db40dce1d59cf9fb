# The project's ctest helpers (tests/CMakeLists.txt), for the tests that are
# scripts rather than Catch2 cases.
#
# rwhe_add_test(NAME name COMMAND cmd... [ENVIRONMENT VAR=value...]
#               [WORKING_DIRECTORY dir] [CONFIGURATIONS c...] [PROPERTIES p v...])
# One ctest test; it runs in the current build folder unless told otherwise,
# with the environment given (a list of VAR=value). A function's arguments
# are a list: no ';' in the name or in an argument of the command.
function(rwhe_add_test)
  cmake_parse_arguments(arg "" "NAME;WORKING_DIRECTORY" "COMMAND;ENVIRONMENT;CONFIGURATIONS;PROPERTIES"
                        ${ARGN})
  if(NOT arg_NAME OR NOT arg_COMMAND)
    message(FATAL_ERROR "rwhe_add_test: NAME and COMMAND are required")
  endif()
  if(arg_UNPARSED_ARGUMENTS)  # a ';' in a name splits it, the rest lands here
    message(FATAL_ERROR "rwhe_add_test: '${arg_NAME}': unexpected '${arg_UNPARSED_ARGUMENTS}' "
                        "(a test name may not hold ';')")
  endif()
  if(NOT arg_WORKING_DIRECTORY)
    set(arg_WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  endif()
  set(configurations)
  if(arg_CONFIGURATIONS)
    set(configurations CONFIGURATIONS ${arg_CONFIGURATIONS})
  endif()
  add_test(NAME "${arg_NAME}" ${configurations} COMMAND ${arg_COMMAND}
           WORKING_DIRECTORY ${arg_WORKING_DIRECTORY})
  if(arg_ENVIRONMENT)
    set_tests_properties("${arg_NAME}" PROPERTIES ENVIRONMENT "${arg_ENVIRONMENT}")
  endif()
  if(arg_PROPERTIES)
    set_tests_properties("${arg_NAME}" PROPERTIES ${arg_PROPERTIES})
  endif()
endfunction()

# rwhe_add_pytest(NAME name PYTHON interpreter FILE test.py [ARGS a...]
#                 [ENVIRONMENT ...] [CONFIGURATIONS ...] [PROPERTIES ...])
# A pytest file as one ctest test: quiet, no cache in the source tree, its
# tmp_path folders under this build folder (<stem of FILE>_tmp).
function(rwhe_add_pytest)
  cmake_parse_arguments(arg "" "NAME;PYTHON;FILE" "ARGS;ENVIRONMENT;CONFIGURATIONS;PROPERTIES" ${ARGN})
  if(arg_UNPARSED_ARGUMENTS)
    message(FATAL_ERROR "rwhe_add_pytest: '${arg_NAME}': unexpected '${arg_UNPARSED_ARGUMENTS}' "
                        "(a test name may not hold ';')")
  endif()
  get_filename_component(stem ${arg_FILE} NAME_WE)
  set(forward)
  foreach(key ENVIRONMENT CONFIGURATIONS PROPERTIES)
    if(arg_${key})
      list(APPEND forward ${key} ${arg_${key}})
    endif()
  endforeach()
  rwhe_add_test(NAME "${arg_NAME}"
    COMMAND ${arg_PYTHON} -m pytest -q -p no:cacheprovider ${arg_ARGS}
            --basetemp=${CMAKE_CURRENT_BINARY_DIR}/${stem}_tmp ${arg_FILE}
    ${forward})
endfunction()
