# pytest suites of the Python package, run by ctest in the venv of
# tools/python-venv.sh with PYTHONPATH=build/python. Without that venv they
# are not registered (configure says so); tools/install-deps.sh creates it.
add_executable(bus_auth_tool bus_auth_tool.c)
target_link_libraries(bus_auth_tool PRIVATE memtirl_bus)

if(NOT EXISTS ${venv_python})
  message(STATUS "Python tests: no venv at ${MEMTIRL_PYTHON_VENV} (run tools/python-venv.sh); not registered")
  return()
endif()
execute_process(COMMAND ${venv_python} -c "import sys; print('%d.%d' % sys.version_info[:2])"
                OUTPUT_VARIABLE venv_version OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT venv_version STREQUAL "${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}")
  message(FATAL_ERROR "the venv ${MEMTIRL_PYTHON_VENV} runs Python ${venv_version} but the extension is built for ${Python3_VERSION}: recreate it with tools/python-venv.sh or set Python3_EXECUTABLE")
endif()

set(py_env "PYTHONPATH=${CMAKE_BINARY_DIR}/python" "MEMTIRL_BUS_AUTH_TOOL=$<TARGET_FILE:bus_auth_tool>"
           "MEMTIRL_SOURCE_DIR=${PROJECT_SOURCE_DIR}" "PYTHONDONTWRITEBYTECODE=1")
foreach(suite core learn bus bridge examples)
  add_test(NAME python.${suite}
    COMMAND ${venv_python} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_${suite}.py)
  set_tests_properties(python.${suite} PROPERTIES LABELS unit ENVIRONMENT "${py_env}" TIMEOUT 120)
endforeach()

# Python on the bus against the real daemon (LCM port 7681, label integration).
if("tests" IN_LIST MEMTIRL_COMPONENTS AND TARGET memtirl-learner)
  add_test(NAME python.lcm_daemon
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lcm_daemon.sh ${CMAKE_BINARY_DIR}/bin 7681 ${PROJECT_SOURCE_DIR}
            ${venv_python} ${CMAKE_BINARY_DIR}/python)
  set_tests_properties(python.lcm_daemon PROPERTIES LABELS integration TIMEOUT 180)
endif()
