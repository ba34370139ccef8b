# memtirl_add_lcmtypes(<name> FILES a_t.lcm ...)
#
# Generates C, C++ and Java bindings for the given LCM type files at build
# time and defines:
#   <name>_c    static library of the C bindings (links lcm)
#   <name>_cpp  interface library with the C++ headers
#   <name>_jar  target building <name>.jar for lcm-spy (LCM_TYPES_JAR_<name>)
#   <name>_wire static C library of the generated wire checks
#               (memtirl/wire_check.h, lcmtypes/gen_wire_checks.py)
# Debian's lcm-gen 1.3.1 exits 0 even when it fails and does not create output
# folders, so the generation step (cmake/run_lcm_gen.cmake) creates the folders
# and fails the build if any expected file was not written.
function(memtirl_add_lcmtypes name)
  cmake_parse_arguments(ARG "" "PACKAGE" "FILES" ${ARGN})
  if(NOT ARG_PACKAGE)
    set(ARG_PACKAGE memtirl)
  endif()
  set(out ${CMAKE_CURRENT_BINARY_DIR}/gen)
  set(c_sources "")
  set(c_headers "")
  set(cpp_headers "")
  set(java_sources "")
  set(lcm_files "")
  foreach(f ${ARG_FILES})
    get_filename_component(abs ${f} ABSOLUTE)
    get_filename_component(base ${f} NAME_WE)
    list(APPEND lcm_files ${abs})
    list(APPEND c_sources ${out}/c/${ARG_PACKAGE}_${base}.c)
    list(APPEND c_headers ${out}/c/${ARG_PACKAGE}_${base}.h)
    list(APPEND cpp_headers ${out}/cpp/${ARG_PACKAGE}/${base}.hpp)
    list(APPEND java_sources ${out}/java/${ARG_PACKAGE}/${base}.java)
  endforeach()
  set(expected ${c_sources} ${c_headers} ${cpp_headers} ${java_sources})
  add_custom_command(
    OUTPUT ${expected}
    COMMAND ${CMAKE_COMMAND} -DLCM_GEN=${LCM_GEN_EXECUTABLE} -DOUT=${out}
            "-DLCM_FILES=${lcm_files}" "-DEXPECTED=${expected}"
            -P ${PROJECT_SOURCE_DIR}/cmake/run_lcm_gen.cmake
    DEPENDS ${lcm_files} ${PROJECT_SOURCE_DIR}/cmake/run_lcm_gen.cmake
    COMMENT "lcm-gen: ${name} (C, C++, Java)"
    VERBATIM)
  # Every consumer depends on this one target, so that with Makefile
  # generators the generation rule (which every target listing the outputs
  # would otherwise run on its own) runs once, before any of them.
  add_custom_target(${name}_gen DEPENDS ${expected})

  add_library(${name}_c STATIC ${c_sources})
  add_dependencies(${name}_c ${name}_gen)
  target_include_directories(${name}_c PUBLIC ${out}/c)
  target_link_libraries(${name}_c PUBLIC PkgConfig::LCM)
  # Generated code is not ours to fix.
  target_compile_options(${name}_c PRIVATE -Wno-unused-parameter -Wno-sign-compare)

  add_library(${name}_cpp INTERFACE)
  add_dependencies(${name}_cpp ${name}_gen)
  target_include_directories(${name}_cpp INTERFACE ${out}/cpp)
  target_link_libraries(${name}_cpp INTERFACE PkgConfig::LCM)

  # Wire checks: a separate folder, since run_lcm_gen.cmake empties ${out}.
  set(wire ${CMAKE_CURRENT_BINARY_DIR}/wire)
  set(wire_outputs ${wire}/memtirl/wire_check.h ${wire}/wire_check.c)
  add_custom_command(
    OUTPUT ${wire_outputs}
    COMMAND ${CMAKE_COMMAND} -DPYTHON=${Python3_EXECUTABLE}
            -DGENERATOR=${PROJECT_SOURCE_DIR}/lcmtypes/gen_wire_checks.py -DOUT=${wire}
            "-DLCM_FILES=${lcm_files}" "-DEXPECTED=${wire_outputs}"
            -P ${PROJECT_SOURCE_DIR}/cmake/run_wire_gen.cmake
    DEPENDS ${lcm_files} ${PROJECT_SOURCE_DIR}/lcmtypes/gen_wire_checks.py
            ${PROJECT_SOURCE_DIR}/lcmtypes/gen_wire_json.py
            ${PROJECT_SOURCE_DIR}/cmake/run_wire_gen.cmake
    COMMENT "gen_wire_checks.py: ${name} wire checks (C)"
    VERBATIM)
  add_custom_target(${name}_wire_gen DEPENDS ${wire_outputs})
  add_library(${name}_wire STATIC ${wire}/wire_check.c)
  add_dependencies(${name}_wire ${name}_wire_gen)
  target_include_directories(${name}_wire PUBLIC ${wire})

  set(jar ${CMAKE_BINARY_DIR}/share/java/${name}.jar)
  add_custom_command(
    OUTPUT ${jar}
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${out}/classes
    COMMAND ${CMAKE_COMMAND} -E make_directory ${out}/classes ${CMAKE_BINARY_DIR}/share/java
    COMMAND ${Java_JAVAC_EXECUTABLE} -nowarn -cp ${LCM_JAR} -d ${out}/classes ${java_sources}
    COMMAND ${Java_JAR_EXECUTABLE} cf ${jar} -C ${out}/classes .
    DEPENDS ${java_sources}
    COMMENT "javac: ${name}.jar for lcm-spy"
    VERBATIM)
  add_custom_target(${name}_jar ALL DEPENDS ${jar})
  add_dependencies(${name}_jar ${name}_gen)
  set(LCM_TYPES_JAR_${name} ${jar} CACHE INTERNAL "")
endfunction()
