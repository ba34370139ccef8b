# memtirl_bus: authentication trailers and the local-only rule for the LCM bus
# (docs/security.md). C11, usable from C and C++.
# libsodium: XChaCha20 and Poly1305 for the trailers (docs/security.md).
pkg_check_modules(SODIUM QUIET IMPORTED_TARGET libsodium>=1.0.18)
if(NOT SODIUM_FOUND)
  message(FATAL_ERROR "libsodium (>= 1.0.18) not found: apt-get install libsodium-dev (or run tools/install-deps.sh)")
endif()

add_library(memtirl_bus STATIC src/bus_auth.c src/bus_local.c)
target_include_directories(memtirl_bus PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(memtirl_bus PUBLIC PkgConfig::LCM PRIVATE PkgConfig::SODIUM Threads::Threads)
# Static library: its users need libsodium at link time too.
target_link_libraries(memtirl_bus INTERFACE PkgConfig::SODIUM Threads::Threads)

add_executable(memtirl-bus-key tools/bus_key.c)
target_link_libraries(memtirl-bus-key PRIVATE memtirl_bus)

# A key for the ctest integration tests, created once per build folder
# (mode 0600); tests get it through MEMTIRL_KEY_FILE in their ENVIRONMENT.
set(MEMTIRL_TEST_KEY_FILE ${CMAKE_BINARY_DIR}/test-bus.key CACHE INTERNAL "")
# A rebuilt tool keeps a usable key (touched, so the rule is satisfied).
add_custom_command(OUTPUT ${MEMTIRL_TEST_KEY_FILE}
  COMMAND sh -c "if $0 --check $1 >/dev/null 2>&1; then touch $1; else rm -f $1 && $0 $1; fi"
          $<TARGET_FILE:memtirl-bus-key> ${MEMTIRL_TEST_KEY_FILE}
  DEPENDS memtirl-bus-key
  COMMENT "memtirl-bus-key: test key for ctest"
  VERBATIM)
add_custom_target(memtirl_test_key ALL DEPENDS ${MEMTIRL_TEST_KEY_FILE})

if(MEMTIRL_BUILD_TESTS)
  add_executable(bus_auth_test tests/bus_auth_test.cpp tests/bus_local_test.cpp
                               tests/bus_lcm_test.cpp)
  # OpenSSL (libssl-dev) only as the second implementation the MACs are checked against.
  find_package(OpenSSL 3.0 QUIET COMPONENTS Crypto)
  if(NOT OpenSSL_FOUND)
    message(FATAL_ERROR "OpenSSL 3 (libcrypto) not found for bus_auth_test: apt-get install libssl-dev (or run tools/install-deps.sh)")
  endif()
  target_link_libraries(bus_auth_test PRIVATE memtirl_bus memtirl_lcmtypes_c PkgConfig::SODIUM
                                              OpenSSL::Crypto GTest::gtest_main)
  gtest_discover_tests(bus_auth_test PROPERTIES LABELS unit)
  # Needs root (network namespaces, veth); skipped (77) otherwise.
  add_test(NAME bus_local_only_netns
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/tests/local_only_netns.sh
            $<TARGET_FILE:bus_local_probe>)
  set_tests_properties(bus_local_only_netns PROPERTIES LABELS integration SKIP_RETURN_CODE 77 RUN_SERIAL TRUE
                       TIMEOUT 60)
  add_executable(bus_local_probe tests/bus_local_probe.c)
  target_link_libraries(bus_local_probe PRIVATE memtirl_bus)
endif()

if(MEMTIRL_BUILD_BENCHMARKS)
  add_executable(bus_auth_bench bench/bus_auth_bench.c)
  target_link_libraries(bus_auth_bench PRIVATE memtirl_bus)
endif()

# memtirl_bus_test_env(): gives every test defined so far in the calling
# directory the build's test key (MEMTIRL_KEY_FILE), appended to whatever
# ENVIRONMENT it already has. Call it at the end of a tests CMakeLists.txt.
function(memtirl_bus_test_env)
  get_property(_tests DIRECTORY PROPERTY TESTS)
  foreach(t ${_tests})
    set_property(TEST ${t} APPEND PROPERTY ENVIRONMENT "MEMTIRL_KEY_FILE=${MEMTIRL_TEST_KEY_FILE}")
  endforeach()
endfunction()
