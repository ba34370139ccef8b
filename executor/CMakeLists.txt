# memtirl-executor: C11 library (mapping, targets, models, demonstrations,
# outcomes; no LCM traffic) and the daemon that drives the simulated arm.
add_library(memtirl_executor STATIC src/executor.c src/wire.c src/follow.c)
target_include_directories(memtirl_executor PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(memtirl_executor PUBLIC memtirl_domain memtirl_lcmtypes_c memtirl_lcmtypes_wire m
                                       PRIVATE memtirl_msgfile)

# The daemon, one file per concern; src/daemon.h is their private header.
add_executable(memtirl-executor src/main.c src/options.c src/handlers.c src/bus_loop.c src/step.c
                                src/record.c src/mode_collect.c src/mode_evaluate.c)
target_link_libraries(memtirl-executor PRIVATE memtirl_proc memtirl_executor memtirl_bus)

if(MEMTIRL_BUILD_TESTS)
  add_executable(executor_tests tests/executor_test.cpp tests/follow_test.cpp)
  target_link_libraries(executor_tests PRIVATE memtirl_executor GTest::gtest_main)
  gtest_discover_tests(executor_tests TEST_PREFIX "executor." PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
endif()

if(MEMTIRL_BUILD_BENCHMARKS)
  add_executable(executor_bench bench/executor_bench.cpp)
  target_link_libraries(executor_bench PRIVATE memtirl_executor benchmark::benchmark)
endif()
