# The learner library: tabular MDP solvers, MaxEnt IRL, ME-MTIRL, metrics,
# model files. learner/daemon (memtirl-learner) and the baselines are added
# by their own CMakeLists/sources when present.
set(MEMTIRL_LEARNER_SOURCES
  src/tabular_mdp.cpp
  src/trajectory.cpp
  src/solvers.cpp
  src/lbfgs.cpp
  src/maxent.cpp
  src/memtirl.cpp
  src/memtirl_warm.cpp
  src/metrics.cpp
  src/model_file.cpp
  src/method_common.cpp
  src/method_registry.cpp
  src/sampling.cpp
  src/experts.cpp
  src/causal_maxent.cpp
  src/likelihood.cpp
  src/vecmath.cpp
  src/policy_eval.cpp)
# Baseline methods (EM-MLIRL, DPM-BIRL) live in src/baselines/ when present.
# MEMTIRL_LEARNER_BASELINES=OFF builds without them (the registry source sees
# MEMTIRL_HAVE_BASELINES=0 and must then leave their entries out).
option(MEMTIRL_LEARNER_BASELINES "Compile learner/src/baselines into memtirl_learner" ON)
set(MEMTIRL_LEARNER_BASELINE_SOURCES "")
if(MEMTIRL_LEARNER_BASELINES)
  file(GLOB MEMTIRL_LEARNER_BASELINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/baselines/*.cpp)
endif()
add_library(memtirl_learner STATIC ${MEMTIRL_LEARNER_SOURCES} ${MEMTIRL_LEARNER_BASELINE_SOURCES})
target_include_directories(memtirl_learner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(memtirl_learner PUBLIC memtirl_domain memtirl_lcmtypes_cpp Eigen3::Eigen
                                      PRIVATE memtirl_suitesparse memtirl_lcmtypes_wire memtirl_msgfile)
if(MEMTIRL_LEARNER_BASELINE_SOURCES)
  target_compile_definitions(memtirl_learner PRIVATE MEMTIRL_HAVE_BASELINES=1)
else()
  target_compile_definitions(memtirl_learner PRIVATE MEMTIRL_HAVE_BASELINES=0)
endif()

if(MEMTIRL_BUILD_TESTS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/tests/CMakeLists.txt)
  add_subdirectory(tests)
endif()
# The baselines' unit tests (learner/tests/baselines, owned with the baselines).
if(MEMTIRL_BUILD_TESTS AND MEMTIRL_LEARNER_BASELINE_SOURCES)
  add_subdirectory(tests/baselines)
endif()
if(MEMTIRL_BUILD_BENCHMARKS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/daemon/CMakeLists.txt)
  add_subdirectory(daemon)
endif()

# The Python package (learner/python, docs/python.md).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/python/CMakeLists.txt)
  add_subdirectory(python)
endif()
