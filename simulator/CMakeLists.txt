# memtirl-sim: the ODE workcell simulator (C, with the OctoMap wrapper in C++).
# One concern per file (docs/simulator.md, "Source layout"); src/sim_internal.h
# is what they share.
add_library(memtirl_sim STATIC
  src/arm.c
  src/command.c
  src/config.c
  src/conveyor.c
  src/gripper.c
  src/planner.c
  src/sensing.c
  src/sim.c
  src/state.c
  src/world.c
  src/octomap_c.cpp)
target_include_directories(memtirl_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(memtirl_sim
  PUBLIC memtirl_lcmtypes_c memtirl_domain
  PRIVATE PkgConfig::ODE memtirl_octomap m)

add_executable(memtirl-sim src/main.c src/clock.c)
target_link_libraries(memtirl-sim PRIVATE memtirl_proc memtirl_sim memtirl_lcmtypes_wire memtirl_bus PkgConfig::LCM)

# In-process calibration driver: scripts the two expert behaviours directly.
add_executable(memtirl-sim-calibrate src/calibrate.c)
target_link_libraries(memtirl-sim-calibrate PRIVATE memtirl_sim memtirl_proc m)

if(MEMTIRL_BUILD_BENCHMARKS)
  add_executable(memtirl-sim-bench src/bench.c)
  target_link_libraries(memtirl-sim-bench PRIVATE memtirl_sim memtirl_proc m)
endif()

if(MEMTIRL_BUILD_TESTS)
  add_executable(sim_tests tests/sim_test.cpp)
  target_link_libraries(sim_tests PRIVATE memtirl_sim PkgConfig::ODE GTest::gtest_main)
  gtest_discover_tests(sim_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
endif()
