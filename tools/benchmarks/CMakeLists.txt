# memtirl-bench-table: Markdown tables of docs/benchmarks.md from the
# experiment's ile_detail.csv files (tools/benchmarks.sh drives it).
add_executable(memtirl-bench-table bench_table.cpp)
target_link_libraries(memtirl-bench-table PRIVATE memtirl_proc)
