add_executable(memtirl-sort-table sort_table.c)
target_link_libraries(memtirl-sort-table PRIVATE memtirl_proc memtirl_lcmtypes_c memtirl_lcmtypes_wire memtirl_msgfile memtirl_bus PkgConfig::LCM m)
