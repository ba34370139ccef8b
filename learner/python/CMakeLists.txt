# The Python package `memtirl` (docs/python.md): the extension memtirl._core
# (pybind11, Debian's pybind11-dev), the pure-Python modules beside it and the
# LCM types for Python (lcm-gen -p) as memtirl.msg, assembled in
# ${CMAKE_BINARY_DIR}/python so that PYTHONPATH=build/python imports it;
# `pip install ./learner/python` builds the same target through scikit-build-core.
# Not built under the sanitizers or libFuzzer: an instrumented extension cannot
# be loaded into an uninstrumented interpreter.
option(MEMTIRL_PYTHON "Build the Python package (learner/python)" ON)
if(NOT MEMTIRL_PYTHON OR MEMTIRL_SANITIZE OR MEMTIRL_FUZZ)
  return()
endif()

# The venv tools/install-deps.sh creates (tools/python-venv.sh): the tests
# run in it, and its pybind11 (PyPI, >= 2.12) is preferred to Debian's 2.10,
# which predates numpy 2 (an extension built with it crashes on numpy 2's
# arrays; Debian's own numpy 1.24 is fine).
set(MEMTIRL_PYTHON_VENV ${PROJECT_SOURCE_DIR}/.venv CACHE PATH "Python venv for the Python tests (tools/python-venv.sh)")
set(venv_python ${MEMTIRL_PYTHON_VENV}/bin/python)
if(EXISTS ${venv_python} AND NOT pybind11_DIR)
  execute_process(COMMAND ${venv_python} -m pybind11 --cmakedir
                  OUTPUT_VARIABLE venv_pybind11 OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(venv_pybind11)
    set(pybind11_DIR ${venv_pybind11} CACHE PATH "pybind11's CMake folder" FORCE)
  endif()
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
if(NOT Python3_Development.Module_FOUND)
  message(FATAL_ERROR "Python headers not found: apt-get install python3-dev (or run tools/install-deps.sh), or configure with -DMEMTIRL_PYTHON=OFF")
endif()
find_package(pybind11 2.10 CONFIG QUIET)
if(pybind11_FOUND AND pybind11_VERSION VERSION_LESS 2.12)
  message(WARNING "pybind11 ${pybind11_VERSION} (${pybind11_DIR}) cannot handle numpy 2: memtirl._core works only with numpy < 2 (run tools/python-venv.sh for a venv with pybind11 >= 2.12)")
endif()
if(NOT pybind11_FOUND)
  message(FATAL_ERROR "pybind11 not found: apt-get install pybind11-dev (or run tools/install-deps.sh), or configure with -DMEMTIRL_PYTHON=OFF")
endif()

# The generators live in tools/problem; when tools/ is not part of this build
# (pip's build of this package), bring in that folder alone.
if(NOT "tools" IN_LIST MEMTIRL_COMPONENTS)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tools/problem ${CMAKE_BINARY_DIR}/python-problem)
endif()

set(pkg ${CMAKE_BINARY_DIR}/python/memtirl)
pybind11_add_module(memtirl_python_core MODULE NO_EXTRAS
  src/module.cpp src/bind_mdp.cpp src/bind_solvers.cpp src/bind_learn.cpp
  src/bind_metrics.cpp src/bind_problem.cpp src/bind_wire.cpp)
set_target_properties(memtirl_python_core PROPERTIES OUTPUT_NAME _core
                      LIBRARY_OUTPUT_DIRECTORY ${pkg})
target_link_libraries(memtirl_python_core PRIVATE memtirl_learner memtirl_problem memtirl_lcmtypes_wire
                                                  memtirl_bus)

# Pure-Python modules, copied at build time (edit them in the source tree).
set(py_sources __init__.py _core.pyi py.typed dense.py bus.py bridge.py msg/__init__.py)
set(py_outputs "")
foreach(f ${py_sources})
  add_custom_command(OUTPUT ${pkg}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/memtirl/${f} ${pkg}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/memtirl/${f} VERBATIM)
  list(APPEND py_outputs ${pkg}/${f})
endforeach()

# LCM types for Python: lcm-gen -p writes <ppath>/memtirl/<type>.py (its
# own __init__.py is replaced by msg/__init__.py above, which also lists the
# types); like the C step, every expected file must have been written.
file(GLOB lcm_abs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/lcmtypes/*.lcm)
set(lcm_py "")
foreach(f ${lcm_abs})
  get_filename_component(base ${f} NAME_WE)
  list(APPEND lcm_py ${pkg}/msg/${base}.py)
endforeach()
add_custom_command(OUTPUT ${lcm_py}
  COMMAND ${CMAKE_COMMAND} -DLCM_GEN=${LCM_GEN_EXECUTABLE} -DOUT=${CMAKE_BINARY_DIR}/python/lcmgen
          -DDEST=${pkg}/msg "-DLCM_FILES=${lcm_abs}" "-DEXPECTED=${lcm_py}"
          -P ${PROJECT_SOURCE_DIR}/cmake/run_lcm_gen_python.cmake
  DEPENDS ${lcm_abs} ${PROJECT_SOURCE_DIR}/cmake/run_lcm_gen_python.cmake
  COMMENT "lcm-gen: memtirl LCM types for Python (memtirl.msg)"
  VERBATIM)
add_custom_target(memtirl_python ALL DEPENDS memtirl_python_core ${py_outputs} ${lcm_py})

if(SKBUILD)
  install(DIRECTORY ${pkg} DESTINATION . PATTERN "__pycache__" EXCLUDE)
endif()

if(MEMTIRL_BUILD_TESTS)
  add_subdirectory(tests)
endif()

# The C++ half of bench/solve_overhead.py (docs/performance.md, "Python").
if(MEMTIRL_BUILD_BENCHMARKS)
  add_executable(memtirl_python_overhead_bench bench/solve_overhead.cpp)
  target_link_libraries(memtirl_python_overhead_bench PRIVATE memtirl_learner)
endif()
