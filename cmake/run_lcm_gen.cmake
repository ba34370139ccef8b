# Runs lcm-gen for C, C++ and Java and checks that every expected file exists.
# Invoked by memtirl_add_lcmtypes() with LCM_GEN, OUT, LCM_FILES, EXPECTED.
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT}/c ${OUT}/cpp ${OUT}/java)
foreach(lang_args "-c;--c-cpath;${OUT}/c;--c-hpath;${OUT}/c"
                  "-x;--cpp-hpath;${OUT}/cpp"
                  "-j;--jpath;${OUT}/java")
  execute_process(COMMAND ${LCM_GEN} ${lang_args} ${LCM_FILES}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0 OR err MATCHES "rror")
    message(FATAL_ERROR "lcm-gen ${lang_args} failed (exit ${rc}):\n${out}\n${err}")
  endif()
endforeach()
set(missing "")
foreach(f ${EXPECTED})
  if(NOT EXISTS ${f})
    list(APPEND missing ${f})
  endif()
endforeach()
if(missing)
  string(REPLACE ";" "\n  " missing_lines "${missing}")
  message(FATAL_ERROR "lcm-gen did not write these files (a type name must match its file name):\n  ${missing_lines}")
endif()
