# Tools: the experiment drivers, the command-line client, and shell wrappers.
foreach(sub experiment cli octomap wait logcheck table digest render benchmarks relay)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
add_subdirectory(problem)
