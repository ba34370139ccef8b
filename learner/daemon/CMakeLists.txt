# memtirl-learner: the learning daemon (library memtirl_daemon + executable).
add_library(memtirl_daemon STATIC src/store.cpp src/store_mirror.cpp src/validate.cpp src/daemon.cpp src/limiter.cpp
                           src/incremental.cpp)
target_include_directories(memtirl_daemon PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(memtirl_daemon PUBLIC memtirl_learner memtirl_domain memtirl_lcmtypes_cpp memtirl_lcmtypes_wire memtirl_proc
                                     memtirl_bus
                                     PkgConfig::LCM Threads::Threads
                              PRIVATE ZLIB::ZLIB)

add_executable(memtirl-learner src/main.cpp)
target_link_libraries(memtirl-learner PRIVATE memtirl_daemon)

if(MEMTIRL_BUILD_TESTS)
  add_executable(learner_daemon_tests tests/store_test.cpp tests/store_mirror_test.cpp tests/validate_test.cpp tests/limiter_test.cpp
                 tests/incremental_test.cpp)
  target_link_libraries(learner_daemon_tests PRIVATE memtirl_daemon GTest::gtest_main)
  # A store written before the store used zlib's CRC (store_test.cpp).
  target_compile_definitions(learner_daemon_tests PRIVATE
                             MEMTIRL_DAEMON_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/tests/data")
  gtest_discover_tests(learner_daemon_tests PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
endif()
