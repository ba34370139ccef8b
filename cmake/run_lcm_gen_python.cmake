# Runs lcm-gen -p into OUT and copies the generated type modules of package
# memtirl into DEST (the Python package memtirl.msg), checking that every
# expected file exists (lcm-gen 1.3.1 exits 0 even when it fails).
# Invoked by learner/python/CMakeLists.txt with LCM_GEN, OUT, DEST, LCM_FILES, EXPECTED.
file(REMOVE_RECURSE ${OUT})
file(MAKE_DIRECTORY ${OUT} ${DEST})
execute_process(COMMAND ${LCM_GEN} -p --ppath ${OUT} ${LCM_FILES}
                RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR err MATCHES "rror")
  message(FATAL_ERROR "lcm-gen -p failed (exit ${rc}):\n${out}\n${err}")
endif()
# The generated code names nested types as package memtirl
# (`import memtirl.learned_behaviour_t`, then memtirl.learned_behaviour_t.x);
# they live in memtirl.msg here, so those references are rewritten to
# private aliases of the classes.
file(GLOB generated ${OUT}/memtirl/*_t.py)
foreach(f ${generated})
  get_filename_component(name ${f} NAME)
  file(READ ${f} text)
  string(REGEX REPLACE "import memtirl\\.([a-z0-9_]+_t)" "from memtirl.msg.\\1 import \\1 as _memtirl_\\1" text "${text}")
  string(REGEX REPLACE "memtirl\\.([a-z0-9_]+_t)" "_memtirl_\\1" text "${text}")
  file(WRITE ${DEST}/${name} "${text}")
endforeach()
set(missing "")
foreach(f ${EXPECTED})
  if(NOT EXISTS ${f})
    list(APPEND missing ${f})
  endif()
endforeach()
if(missing)
  string(REPLACE ";" "\n  " missing_lines "${missing}")
  message(FATAL_ERROR "lcm-gen -p did not write these files (a type name must match its file name):\n  ${missing_lines}")
endif()
