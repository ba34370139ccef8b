# Integration tests of memtirl-learner and the memtirl CLI (label
# "integration"); each test has its own LCM port in 7650-7669.
# They need the daemon (learner/daemon, built with the learner component).
if(NOT TARGET memtirl-learner OR NOT TARGET memtirl)
  message(STATUS "tests/learner: skipped (memtirl-learner or memtirl is not part of this build)")
  return()
endif()
add_executable(learner_test_tool learner_test_tool.cpp)
target_link_libraries(learner_test_tool PRIVATE memtirl_learner memtirl_domain memtirl_lcmtypes_cpp
                                        memtirl_lcmtypes_wire memtirl_bus PkgConfig::LCM)

set(_learner_it_port 7651)
foreach(t learn_two_behaviours kill9_restart malformed_messages status_during_learning
          store_corruption full_disk kill9_loop sender_flood hostile_bus file_mdp)
  add_test(NAME learner.${t}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${t}.sh ${CMAKE_BINARY_DIR}/bin ${_learner_it_port}
                        ${PROJECT_SOURCE_DIR})
  set_tests_properties(learner.${t} PROPERTIES LABELS integration TIMEOUT 180)
  math(EXPR _learner_it_port "${_learner_it_port} + 1")
endforeach()
# full_disk needs root (a tmpfs in a private mount namespace); it exits 77 without.
set_tests_properties(learner.full_disk PROPERTIES SKIP_RETURN_CODE 77)

# Incremental mode: a third behaviour mid-stream (docs/learner-daemon.md).
add_test(NAME learner.incremental_stream
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/incremental_stream.sh ${CMAKE_BINARY_DIR}/bin 7666 ${PROJECT_SOURCE_DIR})
set_tests_properties(learner.incremental_stream PROPERTIES LABELS integration TIMEOUT 600)

# The build's bus key for every test above (common/bus).
memtirl_bus_test_env()
