# memtirl_msgfile: the one reader of files that hold one LCM encoding (model
# files), with one size limit (docs/security.md, "Model files"). C11.
add_library(memtirl_msgfile STATIC src/msg_file.c)
target_include_directories(memtirl_msgfile PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(memtirl_msgfile PUBLIC memtirl_lcmtypes_wire PRIVATE memtirl_proc)

if(MEMTIRL_BUILD_TESTS)
  add_executable(msg_file_tests tests/msg_file_test.cpp)
  target_link_libraries(msg_file_tests PRIVATE memtirl_msgfile memtirl_proc GTest::gtest_main)
  gtest_discover_tests(msg_file_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
endif()
