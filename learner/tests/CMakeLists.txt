add_executable(learner_tests solvers_test.cpp learning_test.cpp model_file_test.cpp lbfgs_test.cpp
  benchmark_metrics_test.cpp
               selection_test.cpp vecmath_test.cpp policy_eval_test.cpp trajectory_forward_test.cpp)
target_link_libraries(learner_tests PRIVATE memtirl_learner memtirl_lcmtypes_c memtirl_msgfile GTest::gtest_main)
# vecmath_test reaches the private kernels (learner/src/vecmath.hpp).
target_include_directories(learner_tests PRIVATE ${PROJECT_SOURCE_DIR}/learner/src)
target_compile_definitions(learner_tests PRIVATE MEMTIRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(learner_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

# Incremental ME-MTIRL (memtirl_learn_warm).
add_executable(learner_incremental_tests incremental_test.cpp)
target_link_libraries(learner_incremental_tests PRIVATE memtirl_learner memtirl_lcmtypes_c GTest::gtest_main)
target_compile_definitions(learner_incremental_tests PRIVATE MEMTIRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(learner_incremental_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
target_include_directories(learner_incremental_tests PRIVATE ${PROJECT_SOURCE_DIR}/learner/src)
