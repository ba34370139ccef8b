# Whole-system tests: the real processes through tools/launch.sh, each test
# on its own LCM port (7671-7679).
set(run ${CMAKE_CURRENT_BINARY_DIR}/pipeline-run)
add_test(NAME system.pipeline
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/pipeline.sh ${PROJECT_SOURCE_DIR}
                 ${CMAKE_BINARY_DIR} ${run} 7671)
set_tests_properties(system.pipeline PROPERTIES LABELS integration TIMEOUT 900
                     FIXTURES_SETUP system_run RUN_SERIAL TRUE)
add_test(NAME system.log_decodes_every_channel
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/log_decodes.sh ${CMAKE_BINARY_DIR} ${run})
set_tests_properties(system.log_decodes_every_channel PROPERTIES LABELS integration TIMEOUT 120
                     FIXTURES_REQUIRED system_run)
add_test(NAME system.replay_gives_same_model
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/replay.sh ${PROJECT_SOURCE_DIR}
                 ${CMAKE_BINARY_DIR} ${run} 7672)
set_tests_properties(system.replay_gives_same_model PROPERTIES LABELS integration TIMEOUT 600
                     FIXTURES_REQUIRED system_run)
add_test(NAME system.crash_is_reported
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/crash_reported.sh ${PROJECT_SOURCE_DIR}
                 ${CMAKE_BINARY_DIR} 7673)
set_tests_properties(system.crash_is_reported PROPERTIES LABELS integration TIMEOUT 300)

# The executor following the learner: a second model is evaluated (docs/executor.md).
add_test(NAME system.executor_follows_new_models
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/executor_follow.sh ${PROJECT_SOURCE_DIR}
                 ${CMAKE_BINARY_DIR} 7675)
set_tests_properties(system.executor_follows_new_models PROPERTIES LABELS integration TIMEOUT 180)

# Forged, wrongly signed and replayed messages (docs/security.md).
add_executable(bus-forge bus_forge.c)
target_link_libraries(bus-forge PRIVATE memtirl_bus memtirl_lcmtypes_c)
add_test(NAME system.forged_messages_take_no_action
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/forged_messages.sh ${PROJECT_SOURCE_DIR}
                 ${CMAKE_BINARY_DIR} 7674)
set_tests_properties(system.forged_messages_take_no_action PROPERTIES LABELS integration TIMEOUT 180)

# A fleet: two cells and a learner in three network namespaces (tools/fleet.sh;
# needs root, else skipped).
add_test(NAME system.fleet_two_cells
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fleet_two_cells.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(system.fleet_two_cells PROPERTIES LABELS integration TIMEOUT 180 SKIP_RETURN_CODE 77
                     RUN_SERIAL TRUE)
add_test(NAME system.fleet_link_cut
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fleet_link_cut.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(system.fleet_link_cut PROPERTIES LABELS integration TIMEOUT 180 SKIP_RETURN_CODE 77
                     RUN_SERIAL TRUE)
add_test(NAME system.relay_signed_only
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/relay_signed_only.sh ${CMAKE_BINARY_DIR} 7803)
set_tests_properties(system.relay_signed_only PROPERTIES LABELS integration TIMEOUT 60)

# The build's bus key for every test above (common/bus).
memtirl_bus_test_env()
