# memtirl: the command-line client of the learner daemon.
add_executable(memtirl memtirl.cpp cli_common.cpp cmd_learn.cpp cmd_status.cpp learn_files.cpp)
target_link_libraries(memtirl PRIVATE memtirl_proc memtirl_domain memtirl_lcmtypes_cpp memtirl_lcmtypes_wire memtirl_bus PkgConfig::LCM memtirl_learner)

if(MEMTIRL_BUILD_TESTS AND TARGET memtirl-experiment AND TARGET memtirl)
  # Learning on problem files (the files are in tools/experiment/testdata; the
  # test lives here because tools/cli is configured after tools/experiment): --mdp/--expert/--demos/--instances/--random-experts,
  # memtirl learn-files, and bad input (issue 11).
  add_test(NAME memtirl_problem_files
    COMMAND sh ${PROJECT_SOURCE_DIR}/tools/experiment/testdata/problem_files_test.sh
      $<TARGET_FILE:memtirl-experiment> $<TARGET_FILE:memtirl-solve> $<TARGET_FILE:memtirl>
      ${PROJECT_SOURCE_DIR}/tools/experiment/testdata ${PROJECT_SOURCE_DIR}/config/experts.ini)
  set_tests_properties(memtirl_problem_files PROPERTIES LABELS unit TIMEOUT 120)
endif()
