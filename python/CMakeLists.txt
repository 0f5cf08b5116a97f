# Python bindings, built when Debian's python3-pybind11 (and python3-dev) are present. The module
# is built against /usr/bin/python3, the interpreter with Debian's python3-* packages.
set(Python_EXECUTABLE /usr/bin/python3)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "aerom: pybind11 not found; Python bindings not built")
  return()
endif()
# The package `aerom`: the compiled bindings (aerom._core, re-exported by aerom/__init__.py) and
# the pure-Python modules beside them (aerom.sweep). Laid out in the build tree as installed, so
# PYTHONPATH=build/python imports the same package.
pybind11_add_module(aerom_python NO_EXTRAS aerom_python.cpp plan_report_bindings.cpp)
set_target_properties(aerom_python PROPERTIES OUTPUT_NAME _core LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/aerom)
target_link_libraries(aerom_python PRIVATE aerom::planning aerom_warnings)
set(AEROM_PYTHON_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/aerom/__init__.py ${CMAKE_CURRENT_SOURCE_DIR}/aerom/sweep.py
  ${CMAKE_CURRENT_SOURCE_DIR}/aerom/_fork_server.py ${CMAKE_CURRENT_SOURCE_DIR}/aerom/view.py
  ${CMAKE_CURRENT_SOURCE_DIR}/aerom/view_template.html)
add_custom_command(TARGET aerom_python POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${AEROM_PYTHON_SOURCES} ${CMAKE_CURRENT_BINARY_DIR}/aerom/
  COMMENT "aerom: Python package sources into the build tree")
set_property(TARGET aerom_python APPEND PROPERTY LINK_DEPENDS ${AEROM_PYTHON_SOURCES})
if(AEROM_BUILD_TESTS)
  # -P: import the package of the build tree, not the sources in python/aerom beside the scripts.
  add_test(NAME python_bindings COMMAND /usr/bin/python3 -P ${CMAKE_CURRENT_SOURCE_DIR}/test_python.py)
  set_tests_properties(python_bindings PROPERTIES ENVIRONMENT
    "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};AEROM_SOURCE_DIR=${PROJECT_SOURCE_DIR};AEROM_EXECUTABLE=$<TARGET_FILE:aerom>")
  # aerom.sweep on a 2-worker LocalCluster (Debian's python3-distributed).
  add_test(NAME python_sweep COMMAND /usr/bin/python3 -P ${CMAKE_CURRENT_SOURCE_DIR}/test_sweep.py)
  set_tests_properties(python_sweep PROPERTIES TIMEOUT 300 ENVIRONMENT
    "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};AEROM_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  # aerom.sweep on a real scheduler and worker processes on 127.0.0.1 (Debian's /usr/bin/dask).
  add_test(NAME python_cluster COMMAND /usr/bin/python3 -P ${CMAKE_CURRENT_SOURCE_DIR}/test_cluster.py)
  set_tests_properties(python_cluster PROPERTIES TIMEOUT 300 ENVIRONMENT
    "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};AEROM_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  # The README's usage lines against --help, and the defaults and names the CLI and Python share.
  add_test(NAME python_readme COMMAND /usr/bin/python3 -P ${CMAKE_CURRENT_SOURCE_DIR}/test_readme.py $<TARGET_FILE:aerom>)
  set_tests_properties(python_readme PROPERTIES TIMEOUT 60
                       ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};AEROM_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  # Every figure of scripts/plot_case.py on the ten examples: distinct tick labels, legends off
  # the data, every legend entry drawn in its style.
  add_test(NAME python_figures COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_figures.py $<TARGET_FILE:aerom>)
  set_tests_properties(python_figures PROPERTIES TIMEOUT 300 ENVIRONMENT "AEROM_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  # The 3D views (aerom.view, scripts/view_case.py) and view.html in headless Chromium.
  add_test(NAME python_view COMMAND /usr/bin/python3 -P ${CMAKE_CURRENT_SOURCE_DIR}/test_view.py $<TARGET_FILE:aerom>)
  set_tests_properties(python_view PROPERTIES TIMEOUT 300 ENVIRONMENT
    "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};AEROM_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  # bench/random_cases.py on one case of each kind (random robots, made targets reached, no crash).
  add_test(NAME python_random_cases COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/bench/random_cases.py
           --count 7 --timeout 120 --aerom $<TARGET_FILE:aerom>)
  set_tests_properties(python_random_cases PROPERTIES TIMEOUT 300 ENVIRONMENT
    "AEROM_PYTHON_DIR=${CMAKE_CURRENT_BINARY_DIR}")
endif()
# Installed into the interpreter's dist-packages under the prefix (Debian's /usr/bin/python3 puts
# /usr/local/lib/python3.X/dist-packages on sys.path), so `import aerom` works after
# `cmake --install build`.
execute_process(COMMAND ${Python_EXECUTABLE} -c "import sys; print('python%d.%d' % sys.version_info[:2])"
  OUTPUT_VARIABLE AEROM_PYTHON_VERSION OUTPUT_STRIP_TRAILING_WHITESPACE)
set(AEROM_PYTHON_INSTALL_DIR lib/${AEROM_PYTHON_VERSION}/dist-packages CACHE STRING
  "Where `cmake --install` puts the Python module (relative to the prefix)")
install(TARGETS aerom_python LIBRARY DESTINATION ${AEROM_PYTHON_INSTALL_DIR}/aerom)
install(FILES ${AEROM_PYTHON_SOURCES} DESTINATION ${AEROM_PYTHON_INSTALL_DIR}/aerom)
