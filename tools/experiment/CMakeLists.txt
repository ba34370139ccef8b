# memtirl-solve (one MDP, one reward -> JSON; expert model files) and
# memtirl-experiment (the ILE experiment of the paper's figure).
add_executable(memtirl-solve memtirl_solve.cpp)
target_link_libraries(memtirl-solve PRIVATE memtirl_learner memtirl_proc)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/memtirl_experiment.cpp)
  add_executable(memtirl-experiment memtirl_experiment.cpp experiment.cpp figure.cpp
    results.cpp partial.cpp)
  target_include_directories(memtirl-experiment PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(memtirl-experiment PRIVATE memtirl_learner memtirl_proc Threads::Threads)
  target_compile_definitions(memtirl-experiment PRIVATE
    MEMTIRL_DEFAULT_EXPERTS="${PROJECT_SOURCE_DIR}/config/experts.ini")
endif()

if(MEMTIRL_BUILD_TESTS)
  # The exported MDP must give exactly the numbers of the built-in one.
  add_test(NAME memtirl_solve_export_roundtrip
    COMMAND sh -c "set -e; d=$(mktemp -d); trap 'rm -rf $d' EXIT; \
      '$<TARGET_FILE:memtirl-solve>' --export-mdp $d/onion.json; \
      '$<TARGET_FILE:memtirl-solve>' --mdp $d/onion.json --theta 0.1,0,0,0.22,-0.12,0.44,0,-0.12 > $d/a.json; \
      '$<TARGET_FILE:memtirl-solve>' --onion --theta 0.1,0,0,0.22,-0.12,0.44,0,-0.12 > $d/b.json; \
      cmp $d/a.json $d/b.json; grep -q optimal_value_start $d/a.json; \
      '$<TARGET_FILE:memtirl-solve>' --experts default --model-out $d/experts.model; test -s $d/experts.model; \
      if '$<TARGET_FILE:memtirl-solve>' --onion --theta 1,2 2>$d/err; then exit 1; fi; grep -q '8 features' $d/err")
  set_tests_properties(memtirl_solve_export_roundtrip PROPERTIES LABELS unit)
  add_test(NAME memtirl_experiment_small
    COMMAND sh -c "set -e; d=$(mktemp -d); trap 'rm -rf $d' EXIT; \
      '$<TARGET_FILE:memtirl-experiment>' --methods memtirl,maxent --n 2,4 --seeds 2 --steps 20 --out $d --no-plot > $d/stdout; \
      head -1 $d/ile.csv | grep -qx 'method,n_demos,seed,ile,ile_pct,clusters,ari,seconds'; \
      test $(wc -l < $d/ile.csv) -eq 9; grep -q memtirl $d/summary.txt; grep -q maxent $d/stdout; \
      grep -q 'title .ME-MTIRL.' $d/ile.gp; grep -q 'title .maxent.' $d/evd.gp; test $(grep -c '^[0-9]' $d/ile.dat) -eq 4")
  set_tests_properties(memtirl_experiment_small PROPERTIES LABELS unit)
  # --shard I/N + --merge = the unsharded sweep, byte for byte apart from timings.
  add_test(NAME memtirl_experiment_shard
    COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/shard_test.sh $<TARGET_FILE:memtirl-experiment>)
  set_tests_properties(memtirl_experiment_shard PROPERTIES LABELS unit TIMEOUT 120)
endif()
