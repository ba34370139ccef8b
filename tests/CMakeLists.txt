# Integration tests: they start the real processes under ctest (label
# "integration"), each on its own LCM port. One folder per area.
foreach(area learner simulator executor system tools)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
