# Finds every dependency the Debian way and stops configure with the name of
# the Debian package to install when one is missing
# (tools/install-deps.sh installs them all).

find_package(PkgConfig)
if(NOT PKG_CONFIG_FOUND)
  message(FATAL_ERROR "pkg-config not found: apt-get install pkg-config (or run tools/install-deps.sh)")
endif()

macro(memtirl_require_pkgconfig prefix module debpkg)
  pkg_check_modules(${prefix} IMPORTED_TARGET ${module})
  if(NOT ${prefix}_FOUND)
    message(FATAL_ERROR "pkg-config module '${module}' not found: apt-get install ${debpkg} (or run tools/install-deps.sh)")
  endif()
endmacro()

memtirl_require_pkgconfig(LCM lcm "liblcm-dev libglib2.0-dev")
memtirl_require_pkgconfig(ODE ode "libode-dev")

find_program(LCM_GEN_EXECUTABLE lcm-gen)
if(NOT LCM_GEN_EXECUTABLE)
  message(FATAL_ERROR "lcm-gen not found: apt-get install liblcm-bin")
endif()

# lcmtypes/gen_wire_checks.py generates the wire checks at build time.
find_package(Python3 COMPONENTS Interpreter QUIET)
if(NOT Python3_Interpreter_FOUND)
  message(FATAL_ERROR "python3 not found: apt-get install python3 (or run tools/install-deps.sh)")
endif()

macro(memtirl_require_package name debpkg)
  find_package(${name} ${ARGN} QUIET)
  if(NOT ${name}_FOUND)
    message(FATAL_ERROR "${name} not found: apt-get install ${debpkg} (or run tools/install-deps.sh)")
  endif()
endmacro()

memtirl_require_package(Eigen3 libeigen3-dev NO_MODULE)
memtirl_require_package(octomap liboctomap-dev)
memtirl_require_package(Threads libc6-dev)
# crc32() for the learner's store records (learner/daemon/src/store.cpp).
memtirl_require_package(ZLIB zlib1g-dev)
if(MEMTIRL_BUILD_TESTS)
  memtirl_require_package(GTest libgtest-dev)
endif()
if(MEMTIRL_BUILD_BENCHMARKS)
  memtirl_require_package(benchmark libbenchmark-dev)
endif()

# SuiteSparse ships no CMake config on Debian 12 that covers UMFPACK, so find
# it by header and library.
find_path(UMFPACK_INCLUDE_DIR umfpack.h PATH_SUFFIXES suitesparse)
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
foreach(lib umfpack cholmod amd colamd camd ccolamd suitesparseconfig)
  string(TOUPPER ${lib} LIBU)
  find_library(${LIBU}_LIBRARY ${lib})
  if(NOT ${LIBU}_LIBRARY)
    message(FATAL_ERROR "SuiteSparse library '${lib}' not found: apt-get install libsuitesparse-dev")
  endif()
endforeach()
if(NOT UMFPACK_INCLUDE_DIR OR NOT CHOLMOD_INCLUDE_DIR)
  message(FATAL_ERROR "SuiteSparse headers (umfpack.h, cholmod.h) not found: apt-get install libsuitesparse-dev")
endif()
add_library(memtirl_suitesparse INTERFACE)
target_include_directories(memtirl_suitesparse SYSTEM INTERFACE ${UMFPACK_INCLUDE_DIR} ${CHOLMOD_INCLUDE_DIR})
target_link_libraries(memtirl_suitesparse INTERFACE ${UMFPACK_LIBRARY} ${CHOLMOD_LIBRARY}
  ${AMD_LIBRARY} ${COLAMD_LIBRARY} ${CAMD_LIBRARY} ${CCOLAMD_LIBRARY} ${SUITESPARSECONFIG_LIBRARY})

# octomap's Debian config exports plain variables; wrap them in a target.
add_library(memtirl_octomap INTERFACE)
target_include_directories(memtirl_octomap SYSTEM INTERFACE ${OCTOMAP_INCLUDE_DIRS})
target_link_libraries(memtirl_octomap INTERFACE ${OCTOMAP_LIBRARIES})

# Java is needed for the lcm-spy type jar.
find_package(Java COMPONENTS Development QUIET)
if(NOT Java_JAVAC_EXECUTABLE OR NOT Java_JAR_EXECUTABLE)
  message(FATAL_ERROR "javac/jar not found: apt-get install default-jdk-headless")
endif()
find_file(LCM_JAR lcm.jar PATHS /usr/share/java NO_DEFAULT_PATH)
if(NOT LCM_JAR)
  message(FATAL_ERROR "lcm.jar not found: apt-get install liblcm-java")
endif()
