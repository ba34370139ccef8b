# memtirl-log-decode: a jar plus a launcher script in build/bin.
set(jar ${CMAKE_BINARY_DIR}/share/java/memtirl_logdecode.jar)
set(classes ${CMAKE_CURRENT_BINARY_DIR}/classes)
add_custom_command(
  OUTPUT ${jar}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${classes} ${CMAKE_BINARY_DIR}/share/java
  COMMAND ${Java_JAVAC_EXECUTABLE} -nowarn -cp ${LCM_JAR} -d ${classes}
          ${CMAKE_CURRENT_SOURCE_DIR}/LogDecode.java
  COMMAND ${Java_JAR_EXECUTABLE} cf ${jar} -C ${classes} .
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/LogDecode.java
  COMMENT "javac: memtirl-log-decode"
  VERBATIM)
set(types_jar ${CMAKE_BINARY_DIR}/share/java/memtirl_lcmtypes.jar)
file(GENERATE OUTPUT ${CMAKE_BINARY_DIR}/bin/memtirl-log-decode CONTENT
"#!/bin/sh\n# --dump/--dump-all: the JSON-lines dump (C, through the wire checks and bus auth).\ncase \"$1\" in --dump|--dump=*|--dump-all) exec \"$(dirname \"$0\")/memtirl-log-dump\" \"$@\" ;; esac\nexec java -cp '/usr/share/java/lcm.jar:/usr/share/java/jchart2d.jar:${types_jar}:${jar}' LogDecode \"$@\"\n"
  FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
add_custom_target(memtirl_logdecode ALL DEPENDS ${jar} memtirl_lcmtypes_jar)

# memtirl-log-check: the generated wire checks over every event of a log.
add_executable(memtirl-log-check log_check.c)
target_link_libraries(memtirl-log-check PRIVATE memtirl_lcmtypes_wire memtirl_bus PkgConfig::LCM)

# memtirl-log-dump: the JSON-lines dump behind memtirl-log-decode --dump.
add_executable(memtirl-log-dump log_dump.c)
target_link_libraries(memtirl-log-dump PRIVATE memtirl_lcmtypes_wire memtirl_bus memtirl_proc PkgConfig::LCM)

if(MEMTIRL_BUILD_TESTS)
  add_executable(log_dump_sample_log tests/sample_log.c)
  target_link_libraries(log_dump_sample_log PRIVATE memtirl_lcmtypes_wire PkgConfig::LCM)
  add_test(NAME log_dump_roundtrip
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/dump_roundtrip.py
                   $<TARGET_FILE:memtirl-log-dump> $<TARGET_FILE:log_dump_sample_log>
                   ${PROJECT_SOURCE_DIR}/lcmtypes)
  set_tests_properties(log_dump_roundtrip PROPERTIES LABELS unit TIMEOUT 60)
endif()
