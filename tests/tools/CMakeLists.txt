add_test(NAME tools.lcm_spy_lists_types
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lcm_spy_lists_types.sh
                 ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR} 7690)
set_tests_properties(tools.lcm_spy_lists_types PROPERTIES LABELS integration TIMEOUT 60)
add_test(NAME tools.lcm_gen_checks_outputs
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lcm_gen_checks_outputs.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(tools.lcm_gen_checks_outputs PROPERTIES LABELS unit TIMEOUT 60)
add_test(NAME tools.wire_gen_refuses_unbounded
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/wire_gen_refuses_unbounded.sh ${PROJECT_SOURCE_DIR}
                 ${Python3_EXECUTABLE})
set_tests_properties(tools.wire_gen_refuses_unbounded PROPERTIES LABELS unit TIMEOUT 60)

# Strict numeric options and the one exit-code table (README.md "Exit codes").
add_test(NAME tools.bad_numeric_options
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bad_numeric_options.sh
                 ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR} 7691)
set_tests_properties(tools.bad_numeric_options PROPERTIES LABELS integration TIMEOUT 120)
add_test(NAME tools.lcm_unavailable
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lcm_unavailable.sh ${CMAKE_BINARY_DIR} 7692)
set_tests_properties(tools.lcm_unavailable PROPERTIES LABELS integration TIMEOUT 180)
add_test(NAME tools.file_exit_codes
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/file_exit_codes.sh ${CMAKE_BINARY_DIR} 7693)
set_tests_properties(tools.file_exit_codes PROPERTIES LABELS integration TIMEOUT 120)

add_test(NAME tools.lcm_gui_wrappers
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lcm_gui_wrappers.sh
                 ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR} 7694)
set_tests_properties(tools.lcm_gui_wrappers PROPERTIES LABELS integration TIMEOUT 90)
# The reduced docs/benchmarks.md (tools/benchmarks.sh --quick): about 17 CPU
# seconds, longer in wall time on a loaded machine.
add_test(NAME tools.benchmarks_quick
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/benchmarks_quick.sh ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR})
set_tests_properties(tools.benchmarks_quick PROPERTIES LABELS integration TIMEOUT 600)

# The build's bus key for every test above (common/bus).
memtirl_bus_test_env()
