add_executable(learner_tests solvers_test.cpp learning_test.cpp model_file_test.cpp lbfgs_test.cpp
  benchmark_metrics_test.cpp
               selection_test.cpp)
target_link_libraries(learner_tests PRIVATE memtirl_learner memtirl_lcmtypes_c memtirl_msgfile GTest::gtest_main)
target_compile_definitions(learner_tests PRIVATE MEMTIRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(learner_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
