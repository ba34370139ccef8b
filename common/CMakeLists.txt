# Libraries every process links. Each folder is optional so that one can be
# reworked alone; keep this file to add_subdirectory lines.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/proc/CMakeLists.txt)
  add_subdirectory(proc)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bus/CMakeLists.txt)
  add_subdirectory(bus)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/msgfile/CMakeLists.txt)
  add_subdirectory(msgfile)
endif()
