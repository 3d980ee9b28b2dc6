# SPDX-License-Identifier: GPL-3.0-or-later
cmake_minimum_required(VERSION 3.20)
project(rotomill VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

option(ROTOMILL_BUILD_TESTS "Build the unit and regression tests" ON)
option(ROTOMILL_BUILD_BENCH "Build the benchmark programs" ON)
# Sanitized builds (scripts/sanitize.sh): the library and a subset of the unit suite with
# AddressSanitizer and UndefinedBehaviorSanitizer (ctest label "sanitize"); with ROTOMILL_FUZZ
# (clang only) also the libFuzzer targets of tests/fuzz.
option(ROTOMILL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ROTOMILL_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; implies ROTOMILL_SANITIZE)" OFF)
if(ROTOMILL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "ROTOMILL_FUZZ needs clang++ (libFuzzer)")
  endif()
  set(ROTOMILL_SANITIZE ON)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(ROTOMILL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
# ThreadSanitizer on the parallel stages (scripts/tsan.sh), on its own: it excludes ASan.
option(ROTOMILL_TSAN "Build with ThreadSanitizer" OFF)
if(ROTOMILL_TSAN)
  if(ROTOMILL_SANITIZE)
    message(FATAL_ERROR "ROTOMILL_TSAN cannot be combined with ROTOMILL_SANITIZE or ROTOMILL_FUZZ")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

# All dependencies are found here, in one place (Debian 12 packages, see README).
# CGAL first: it puts its own Find modules on CMAKE_MODULE_PATH, so the others use CONFIG.
find_package(CGAL REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TBB REQUIRED CONFIG)
find_package(embree 3 REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)
find_package(nlohmann_json 3 REQUIRED CONFIG)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MAXFLOW REQUIRED IMPORTED_TARGET maxflow)
# OpenVDB (--repair's outer envelope): the library and its headers directly (Debian's find
# module asks for Boost components we do not use).
find_library(OPENVDB_LIBRARY openvdb REQUIRED)
find_path(OPENVDB_INCLUDE_DIR openvdb/openvdb.h REQUIRED)
# lib3mf (3MF input): its pkg-config file asks for libzip's development files as well, which the
# shared library (linked against libzip itself) does not need.
find_library(LIB3MF_LIBRARY 3MF REQUIRED)
find_path(LIB3MF_INCLUDE_DIR Model/COM/NMR_DLLInterfaces.h PATH_SUFFIXES lib3mf REQUIRED)
add_library(lib3mf::lib3mf INTERFACE IMPORTED)
target_link_libraries(lib3mf::lib3mf INTERFACE ${LIB3MF_LIBRARY})
target_include_directories(lib3mf::lib3mf INTERFACE ${LIB3MF_INCLUDE_DIR})
add_library(OpenVDB::openvdb INTERFACE IMPORTED)
target_link_libraries(OpenVDB::openvdb INTERFACE ${OPENVDB_LIBRARY} TBB::tbb)
target_include_directories(OpenVDB::openvdb INTERFACE ${OPENVDB_INCLUDE_DIR})

# tcmalloc's allocator for the programs (rotomill, rotomill_bench): the Booleans make and free
# many small objects; kitten's fabrication is about 5% faster than with the C library's malloc,
# with the same output (docs/fabrication.md). Not with the sanitizers, which bring their own.
# The programs link rotomill_heap (src/heap), which sets the heap's policy (rotomill/heap.h).
option(ROTOMILL_TCMALLOC "Link the programs with tcmalloc_minimal (libgoogle-perftools-dev)" ON)
set(TCMALLOC_MINIMAL_LIBRARY_FOUND OFF)
if(ROTOMILL_TCMALLOC AND NOT ROTOMILL_SANITIZE AND NOT ROTOMILL_TSAN)
  find_library(TCMALLOC_MINIMAL_LIBRARY tcmalloc_minimal)
  if(TCMALLOC_MINIMAL_LIBRARY)
    set(TCMALLOC_MINIMAL_LIBRARY_FOUND ON)
  else()
    message(WARNING "tcmalloc_minimal not found (Debian: libgoogle-perftools-dev): the programs use the C library's malloc")
  endif()
endif()
set(ROTOMILL_ALLOCATOR rotomill_heap)

add_subdirectory(src)
add_subdirectory(app)
if(ROTOMILL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED CONFIG)
  add_subdirectory(tests)
endif()
if(ROTOMILL_BUILD_BENCH)
  add_subdirectory(bench)
endif()
