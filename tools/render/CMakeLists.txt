# memtirl-render: the work cell drawn from a recorded log (software rasterizer,
# FreeType text, libpng frames, ffmpeg video at run time).
pkg_check_modules(PNG libpng)
pkg_check_modules(FREETYPE freetype2)
if(NOT PNG_FOUND)
  message(FATAL_ERROR "pkg-config module 'libpng' not found: apt-get install libpng-dev (or run tools/install-deps.sh)")
endif()
if(NOT FREETYPE_FOUND)
  message(FATAL_ERROR "pkg-config module 'freetype2' not found: apt-get install libfreetype-dev (or run tools/install-deps.sh)")
endif()
add_executable(memtirl-render render_main.cpp scene.cpp raster.cpp)
target_include_directories(memtirl-render SYSTEM PRIVATE ${PNG_INCLUDE_DIRS} ${FREETYPE_INCLUDE_DIRS})
target_link_libraries(memtirl-render PRIVATE memtirl_proc memtirl_lcmtypes_cpp memtirl_lcmtypes_wire memtirl_bus
                      PkgConfig::LCM memtirl_octomap ${PNG_LIBRARIES} ${FREETYPE_LIBRARIES})

if(MEMTIRL_BUILD_TESTS)
  add_test(NAME render_scripted_scene
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/render_scene.py
                   $<TARGET_FILE:memtirl-render> ${PROJECT_SOURCE_DIR}/lcmtypes)
  set_tests_properties(render_scripted_scene PROPERTIES LABELS unit TIMEOUT 60)
endif()
