# tools/launch.sh itself: machine-independent results in lockstep, and every
# way a run can end (ports 7680 and 7700-7709).
add_test(NAME launch.lockstep_same_results_under_load
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lockstep_determinism.sh ${PROJECT_SOURCE_DIR}
                 ${CMAKE_BINARY_DIR} 7680)
set_tests_properties(launch.lockstep_same_results_under_load PROPERTIES LABELS integration TIMEOUT 300
                     RUN_SERIAL TRUE)
set(_port 7700)
foreach(path done keep int term hup failed-step crashed-daemon busy-port bad-experts usage)
  add_test(NAME launch.exit_path.${path}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/exit_paths.sh ${PROJECT_SOURCE_DIR}
                   ${CMAKE_BINARY_DIR} ${_port} ${path})
  set_tests_properties(launch.exit_path.${path} PROPERTIES LABELS integration TIMEOUT 180)
  math(EXPR _port "${_port} + 1")
endforeach()
