# memtirl-run-digest: what must be equal between two runs with the same seeds.
add_executable(memtirl-run-digest run_digest.c)
target_link_libraries(memtirl-run-digest PRIVATE memtirl_proc memtirl_lcmtypes_c memtirl_lcmtypes_wire)
