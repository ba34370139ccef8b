# memtirl-solve (one MDP, one reward -> JSON; expert model files) and
# memtirl-experiment (the ILE experiment of the paper's figure).
add_executable(memtirl-solve memtirl_solve.cpp)
target_link_libraries(memtirl-solve PRIVATE memtirl_learner)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/memtirl_experiment.cpp)
  add_executable(memtirl-experiment memtirl_experiment.cpp experiment.cpp)
  target_include_directories(memtirl-experiment PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(memtirl-experiment PRIVATE memtirl_learner Threads::Threads)
  target_compile_definitions(memtirl-experiment PRIVATE
    MEMTIRL_DEFAULT_EXPERTS="${PROJECT_SOURCE_DIR}/config/experts.ini")
endif()
