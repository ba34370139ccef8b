# Unit tests of the baselines (EM-MLIRL, DPM-BIRL and their Boltzmann solvers).
add_executable(learner_baselines_tests boltzmann_test.cpp em_mlirl_test.cpp dpm_birl_test.cpp
                                       finite_horizon_test.cpp)
target_link_libraries(learner_baselines_tests PRIVATE memtirl_learner GTest::gtest_main)
gtest_discover_tests(learner_baselines_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# Timing of both baselines over the experiment's sizes (prints, asserts nothing).
if(MEMTIRL_BUILD_BENCHMARKS)
  add_executable(memtirl-bench-baselines bench_baselines.cpp)
  target_link_libraries(memtirl-bench-baselines PRIVATE memtirl_learner GTest::gtest)
endif()
