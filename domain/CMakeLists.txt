# The onion-sorting MDP, in C so that every process can link it.
add_library(memtirl_domain STATIC
  src/onion_mdp.c
  src/behaviours.c
  src/trajectory.c
  src/mdp_file.c
  src/mdp_file_read.c
  src/json_stream.c
  src/json.c)
target_include_directories(memtirl_domain PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                          PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(memtirl_domain PUBLIC m)

if(MEMTIRL_BUILD_TESTS)
  add_executable(domain_tests tests/onion_mdp_test.cpp tests/behaviours_test.cpp
                              tests/mdp_file_test.cpp tests/trajectory_test.cpp
                              tests/mdp_file_stream_test.cpp tests/mdp_file_tree_reference.c)
  target_link_libraries(domain_tests PRIVATE memtirl_domain GTest::gtest_main)
  # The stream tests reach the library's private readers (json_stream.h, json.h).
  target_include_directories(domain_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src
                                                  ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  target_compile_definitions(domain_tests PRIVATE
    MEMTIRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(domain_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
endif()
