# memtirl-bus-relay: a work cell's bus <-> the fleet bus (docs/deployment.md).
add_executable(memtirl-bus-relay relay.c)
target_link_libraries(memtirl-bus-relay PRIVATE memtirl_proc memtirl_bus memtirl_lcmtypes_c memtirl_lcmtypes_wire
  PkgConfig::LCM)
