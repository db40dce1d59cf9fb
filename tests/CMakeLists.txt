# One Catch2 executable from every tests/*_test.cc (each named after the
# source it tests: foo_test.cc for foo.cc) and tests/scenarios/*_test.cc
# (end-to-end suites across sources); each TEST_CASE becomes a ctest test.
# Tests that read ../shared/datasets skip with a message where it is absent;
# .ci/run sets RWHE_REQUIRE_SHARED=1 so that CI insists on it.
include(Catch)
include(${PROJECT_SOURCE_DIR}/cmake/rwhe_testing.cmake)
file(GLOB RWHE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc
     ${CMAKE_CURRENT_SOURCE_DIR}/scenarios/*_test.cc)
# Developers may leave out test files while iterating: -DRWHE_TEST_EXCLUDE=regex
if(RWHE_TEST_EXCLUDE)
  list(FILTER RWHE_TEST_SOURCES EXCLUDE REGEX "${RWHE_TEST_EXCLUDE}")
endif()
add_executable(rwhe_tests test_main.cc test_util.cc ${RWHE_TEST_SOURCES})
target_link_libraries(rwhe_tests PRIVATE rwhe::core Catch2::Catch2 nlohmann_json::nlohmann_json opencv_imgproc opencv_imgcodecs opencv_calib3d
                      yaml-cpp)  # ros_export_test.cc reads the YAML back
# The ChArUco and AprilTag tests draw boards and AprilTag grids with the libraries' own patterns.
target_link_libraries(rwhe_tests PRIVATE opencv_aruco apriltag::apriltag apriltag::apriltag-utils)
target_include_directories(rwhe_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(rwhe_tests PRIVATE
  RWHE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  RWHE_BINARY_DIR="${PROJECT_BINARY_DIR}")
rwhe_link_plugins(rwhe_tests)
target_link_libraries(rwhe_tests PRIVATE rwhe::sim)  # scenes, renderer, generator (core/sim)
target_link_libraries(rwhe_tests PRIVATE rwhe::report)  # the HTML report's parts (html_test.cc, scenarios/report_test.cc)
# camera_file_test.cc writes ViSP camera XML with vpXmlParserCamera.
target_link_libraries(rwhe_tests PRIVATE visp_core)
rwhe_warnings(rwhe_tests)
catch_discover_tests(rwhe_tests)

# A solver built outside the tree, loaded at run time with --plugin.
add_library(rwhe_test_plugin MODULE test_plugin.cc)
target_link_libraries(rwhe_test_plugin PRIVATE rwhe::core)
rwhe_warnings(rwhe_test_plugin)
# Plugins that misbehave: solvers that throw or return NaN, a duplicate name.
add_library(rwhe_test_bad_plugin MODULE test_bad_plugin.cc)
target_link_libraries(rwhe_test_bad_plugin PRIVATE rwhe::core)
rwhe_warnings(rwhe_test_bad_plugin)
add_library(rwhe_test_dup_plugin MODULE test_dup_plugin.cc)
target_link_libraries(rwhe_test_dup_plugin PRIVATE rwhe::core)
rwhe_warnings(rwhe_test_dup_plugin)
add_dependencies(rwhe_tests rwhe_test_plugin rwhe_test_bad_plugin rwhe_test_dup_plugin calibrate detect
                 make_dataset make_board study reproduce plan)
target_compile_definitions(rwhe_tests PRIVATE
  RWHE_TEST_PLUGIN="$<TARGET_FILE:rwhe_test_plugin>"
  RWHE_TEST_BAD_PLUGIN="$<TARGET_FILE:rwhe_test_bad_plugin>"
  RWHE_TEST_DUP_PLUGIN="$<TARGET_FILE:rwhe_test_dup_plugin>"
  RWHE_MAKE_DATASET="$<TARGET_FILE:make_dataset>"
  RWHE_PLAN="$<TARGET_FILE:plan>"
  RWHE_MAKE_BOARD="$<TARGET_FILE:make_board>"
  RWHE_REPRODUCE="$<TARGET_FILE:reproduce>"
  RWHE_CALIBRATE="$<TARGET_FILE:calibrate>"
  RWHE_DETECT="$<TARGET_FILE:detect>"
  RWHE_STUDY="$<TARGET_FILE:study>")

# ROS files (tests/ros): calibrate --ros/--ros2 loaded by loaders written
# from easy_handeye's and easy_handeye2's own code, and check_urdf on a
# camera_link description. Debian's python3 (numpy, yaml, pytest); not the
# module, so it runs in every build.
set(rwhe_ros_python /usr/bin/python3)
if(DEFINED Python3_EXECUTABLE)
  set(rwhe_ros_python ${Python3_EXECUTABLE})
endif()
rwhe_add_pytest(NAME "ros: easy_handeye and easy_handeye2 load calibrate's files, and camera_link stays a tree"
  PYTHON ${rwhe_ros_python} FILE ${CMAKE_CURRENT_SOURCE_DIR}/ros/test_ros_files.py
  ENVIRONMENT "RWHE_CALIBRATE=$<TARGET_FILE:calibrate>" "RWHE_DATASETS=${PROJECT_SOURCE_DIR}/datasets"
              PYTHONDONTWRITEBYTECODE=1 PYTHONNOUSERSITE=1)

# bag2dataset (tests/bag): ROS 1 .bag and ROS 2 .mcap/.db3 bags written with
# rosbags from sim_franka (the arm dwelling and moving, tf through static and
# moving edges) read back into datasets that give its poses to 1e-9 and its X
# to 1e-6 m; bad input. Runs with the build's venv (tools/setup_venv.sh,
# which tools/setup.sh runs); without it the test skips, saying so, except
# under CI=true, where it fails. Not under RWHE_SANITIZE (no venv there, and
# the tool is Python).
if(NOT RWHE_SANITIZE)
  set(rwhe_bag_test "bag2dataset: ROS 1 bag, ROS 2 mcap and db3 made from sim_franka give its poses and X")
  rwhe_add_test(NAME "${rwhe_bag_test}"
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bag/run_pytest.sh ${PROJECT_BINARY_DIR}/venv/bin/python
            -q -p no:cacheprovider -rs --basetemp=${CMAKE_CURRENT_BINARY_DIR}/bag_tmp
            ${CMAKE_CURRENT_SOURCE_DIR}/bag/test_bag2dataset.py
    ENVIRONMENT "RWHE_BAG2DATASET=${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/bag2dataset"
                "RWHE_CALIBRATE=$<TARGET_FILE:calibrate>" "RWHE_DATASETS=${PROJECT_SOURCE_DIR}/datasets"
                "RWHE_BINARY_DIR=${PROJECT_BINARY_DIR}" PYTHONDONTWRITEBYTECODE=1 PYTHONNOUSERSITE=1
    PROPERTIES SKIP_REGULAR_EXPRESSION "SKIPPED \\[[0-9]+\\].*venv is missing")
endif()

# An outside project against an installed rwhe (tests/consumer): installs
# this build into a scratch prefix in the build tree, builds the consumer
# with find_package(rwhe) and runs it and the installed calibrate.
add_dependencies(rwhe_tests rwhe_plugins)
rwhe_add_test(NAME "install: an outside project finds rwhe, sees every method and calibrates"
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
          -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_work
          -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)

# No call cycle between core's files (issue 26), from the objects' symbols:
# needs one object a source, so not in a unity build.
if(NOT RWHE_UNITY_BUILD)
  set(rwhe_objects ${PROJECT_BINARY_DIR}/core/CMakeFiles)
  rwhe_add_test(NAME "structure: no call cycle between core's files (from the objects' symbols)"
    COMMAND ${rwhe_ros_python} ${CMAKE_CURRENT_SOURCE_DIR}/structure/call_cycles.py
            ${rwhe_objects}/rwhe_core.dir/src ${rwhe_objects}/rwhe_sim.dir/sim
            ${rwhe_objects}/rwhe_report.dir/report)
endif()

# Tests named after their sources (tests/structure/test_names.py): every
# tests/<stem>_test.cc names a source, every source with logic has one or
# says which test covers it.
rwhe_add_test(NAME "structure: every test file is named after its source, every source has one"
  COMMAND ${rwhe_ros_python} ${CMAKE_CURRENT_SOURCE_DIR}/structure/test_names.py ${PROJECT_SOURCE_DIR})

# plan --next end to end through the tools (tools/benchmark/bench_plan_next.py,
# issue 25): sim_chessboard cut to its first 5 views, the 3 poses plan
# proposes and make_dataset's own 3 random poses, each rendered with the same
# options and seed, added and calibrated (ceres.rp1), X against the truth.
# Seeds 2-9 (seed 1 is the dataset's own: its random poses are the first
# views again); the benchmark's 100 seeds are in the README.
rwhe_add_test(NAME "plan: --next's 3 poses beat make_dataset's random 3 on sim_chessboard's first 5 views, through the tools"
  COMMAND ${rwhe_ros_python} ${PROJECT_SOURCE_DIR}/tools/benchmark/bench_plan_next.py
          --bin $<TARGET_FILE_DIR:plan> --dataset ${PROJECT_SOURCE_DIR}/datasets/sim_chessboard
          --first-seed 2 --seeds 8 --min-wins 6 --work ${CMAKE_CURRENT_BINARY_DIR}/bench_plan_next_test)

# ViSP's core and vision modules without libvisp-dev's package config
# (cmake/visp_core_vision.cmake), what tools/setup.sh installs on a new machine.
rwhe_add_test(NAME "build: ViSP's core and vision modules without its package config"
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/visp_without_config
          -P ${CMAKE_CURRENT_SOURCE_DIR}/visp_without_config.cmake)

# The Python module (core/python, -DRWHE_PYTHON=ON, not built with
# RWHE_SANITIZE): its pytest suite against the build tree's module, with
# the interpreter it was built for; and, like the consumer, from a prefix
# of its own (tests/python/run_install.cmake). pytest keeps no cache and
# Python writes no bytecode in the source tree; its tmp_path folders go
# under this build folder.
if(TARGET rwhe_python)
  add_dependencies(rwhe_tests rwhe_python)
  set(rwhe_python_env "PYTHONPATH=${PROJECT_BINARY_DIR}/python" PYTHONDONTWRITEBYTECODE=1
      PYTHONNOUSERSITE=1 "RWHE_CALIBRATE=${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/calibrate")
  rwhe_add_test(NAME "python: import rwhe from the build tree"
    COMMAND ${Python3_EXECUTABLE} -c "print('rwhe', __import__('rwhe').__version__)"
    ENVIRONMENT ${rwhe_python_env})
  rwhe_add_pytest(NAME "python: pytest tests/python (methods, pose-only and image calibration, bad input)"
    PYTHON ${Python3_EXECUTABLE} FILE ${CMAKE_CURRENT_SOURCE_DIR}/python/test_rwhe.py
    ENVIRONMENT ${rwhe_python_env})
  # The package's Python side: version, the stub against the module, labelled
  # sigma, to_json, write_ros read by easy_handeye's loaders (tests/ros),
  # progress, and Ctrl-C on kuka_1 (../shared) within 0.5 s.
  rwhe_add_pytest(NAME "python: package (version, types, sigma, to_json, write_ros, progress, Ctrl-C)"
    PYTHON ${Python3_EXECUTABLE} FILE ${CMAKE_CURRENT_SOURCE_DIR}/python/test_package.py ARGS -rs
    ENVIRONMENT ${rwhe_python_env})
  rwhe_add_test(NAME "install: python imports rwhe from an installed prefix and calibrates"
    COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/python_install_work
            -DPYTHON=${Python3_EXECUTABLE} -DPYTHON_DIR=${RWHE_PYTHON_INSTALL_DIR}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/python/run_install.cmake)
  # pip install . into a fresh venv (pyproject.toml, scikit-build-core): it
  # builds the module and its libraries again (minutes on 2 cores from cold,
  # ccache and build-wheel/ make a repeat fast), so it is not in the default
  # run: only `ctest -C pip` runs it (.ci/run does). Needs PyPI for the build
  # requirements and numpy.
  rwhe_add_pytest(NAME "python: pip install . into a fresh venv, then import rwhe and calibrate"
    PYTHON ${Python3_EXECUTABLE} FILE ${CMAKE_CURRENT_SOURCE_DIR}/python/test_pip_install.py ARGS -s
    CONFIGURATIONS pip
    ENVIRONMENT "RWHE_VENV_PYTHON=${Python3_EXECUTABLE}" PYTHONDONTWRITEBYTECODE=1
    PROPERTIES TIMEOUT 3000)
  # Both install tests install this build (and write its install_manifest.txt): one at a time.
  set_tests_properties("install: an outside project finds rwhe, sees every method and calibrates"
    "install: python imports rwhe from an installed prefix and calibrates"
    PROPERTIES RESOURCE_LOCK rwhe_install)
endif()

# -DRWHE_SANITIZE=ON: every test, and the tools it starts (they inherit the
# environment), runs with the sanitizer options below; tests/sanitizers/ holds
# the suppressions (third-party stacks only). The options are prepended, so
# ones already in the environment win. The test names are known only after
# discovery, hence a ctest include file that runs after catch's.
if(RWHE_SANITIZE)
  set(rwhe_sanitize_env
    "ASAN_OPTIONS=string_prepend:detect_leaks=1:abort_on_error=1:"
    "LSAN_OPTIONS=string_prepend:suppressions=${CMAKE_CURRENT_SOURCE_DIR}/sanitizers/lsan.supp:print_suppressions=0:"
    "UBSAN_OPTIONS=string_prepend:print_stacktrace=1:halt_on_error=1:")
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/rwhe_tests_sanitize.cmake
    "if(rwhe_tests_TESTS)\n"
    "  set_tests_properties(\${rwhe_tests_TESTS} PROPERTIES ENVIRONMENT_MODIFICATION [==[${rwhe_sanitize_env}]==])\n"
    "endif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/rwhe_tests_sanitize.cmake)
endif()
