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
add_library(OpenVDB::openvdb INTERFACE IMPORTED)
target_link_libraries(OpenVDB::openvdb INTERFACE ${OPENVDB_LIBRARY} TBB::tbb)
target_include_directories(OpenVDB::openvdb INTERFACE ${OPENVDB_INCLUDE_DIR})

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
