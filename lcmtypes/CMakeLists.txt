# Every message type of the system; one type per file, named after it.
file(GLOB MEMTIRL_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)
memtirl_add_lcmtypes(memtirl_lcmtypes FILES ${MEMTIRL_LCM_FILES})
