cmake_minimum_required(VERSION 3.24)
project(pbls VERSION 0.1.0 LANGUAGES CXX)

# Point-based level sets (Corbett 2005) and an offline renderer built on them.
# Every dependency comes from Debian 12 packages; .ci/quickstart installs them.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# The build targets the compiler's baseline (x86-64: SSE2) and runs on any
# CPU of the architecture. The hot loops (MLS fits, Dolbow sums, the ray
# marcher's segment sums) also have AVX2+FMA versions, two to three times
# faster, chosen at run time when the CPU has them
# (pbls/core/include/pbls/core/simd.h).
# PBLS_MARCH compiles everything else for a given CPU too (native,
# x86-64-v3); the binary then needs that CPU.
set(PBLS_MARCH "" CACHE STRING "Value for -march of the whole build, e.g. native or x86-64-v3 (empty: compiler default)")
if(DEFINED CACHE{PBLS_ARCH})
  # PBLS_ARCH defaulted to x86-64-v3; a cache that still holds it would
  # keep building a binary that dies on older CPUs.
  message(WARNING "PBLS_ARCH (${PBLS_ARCH}) is no longer read and was removed from the cache; "
                  "set PBLS_MARCH for a whole-build -march")
  unset(PBLS_ARCH CACHE)
endif()
option(PBLS_BUILD_TESTS "Build the test suite" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
# Under ThreadSanitizer TBB must be instrumented too: Debian's libtbb hands
# tasks between threads through atomics TSan cannot see, so every parallel
# loop reports a false race and a real one in our loop bodies is lost among
# them (tests/README.md, "Sanitizers", builds one into PBLS_TSAN_TBB).
if(CMAKE_CXX_FLAGS MATCHES "-fsanitize=thread")
  get_target_property(pbls_tbb_location TBB::tbb LOCATION)
  if(NOT DEFINED ENV{PBLS_TSAN_TBB} OR NOT pbls_tbb_location MATCHES "^$ENV{PBLS_TSAN_TBB}")
    message(WARNING "ThreadSanitizer build against an uninstrumented TBB (${pbls_tbb_location}): "
                    "its reports are not conclusive; set PBLS_TSAN_TBB to a TSan-built oneTBB (tests/README.md)")
  endif()
endif()
find_package(PkgConfig REQUIRED)
find_package(assimp REQUIRED)

# OpenVDB installs a find module (FindOpenVDB.cmake), not a package config,
# under <prefix>/lib/<multiarch>/cmake/OpenVDB, which find_package does not
# search. Look for it under CMake's own prefixes (CMAKE_PREFIX_PATH, then the
# system ones) and put its folder on the module path. The module needs
# libboost-iostreams-dev and sets BUILD_SHARED_LIBS ON for the whole project
# as a side effect: undo that.
find_path(PBLS_OPENVDB_MODULE_DIR FindOpenVDB.cmake
  PATH_SUFFIXES lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB lib/cmake/OpenVDB lib64/cmake/OpenVDB
  DOC "Folder holding OpenVDB's FindOpenVDB.cmake")
if(NOT PBLS_OPENVDB_MODULE_DIR)
  message(FATAL_ERROR "FindOpenVDB.cmake not found: install libopenvdb-dev (and libboost-iostreams-dev), "
                      "or set PBLS_OPENVDB_MODULE_DIR to the folder that holds it")
endif()
list(APPEND CMAKE_MODULE_PATH ${PBLS_OPENVDB_MODULE_DIR})
find_package(OpenVDB REQUIRED COMPONENTS openvdb)
set(BUILD_SHARED_LIBS OFF)

# Warnings and architecture flags live on an interface target, not global flags.
add_library(pbls_options INTERFACE)
target_compile_options(pbls_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow
  -Wno-unused-parameter)
if(PBLS_MARCH)
  target_compile_options(pbls_options INTERFACE -march=${PBLS_MARCH})
endif()

add_subdirectory(pbls)
add_subdirectory(renderer)
if(PBLS_BUILD_TESTS)
  enable_testing()
  find_package(doctest REQUIRED)
  add_subdirectory(tests)
endif()
# Unity-build settings (the test suites, and everything in the debug-asan
# preset): files that must stay alone.
include(cmake/unity_build.cmake)
