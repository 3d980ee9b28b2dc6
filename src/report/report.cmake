# SPDX-License-Identifier: GPL-3.0-or-later
# Module "report" (include/rotomill/report.h): the HTML report and the PNG pictures of a plan.
# Included from src/CMakeLists.txt after the library target exists.
find_package(meshoptimizer REQUIRED CONFIG)  # Debian libmeshoptimizer-dev: display meshes
find_package(ZLIB REQUIRED)                  # the PNG pictures' deflate and CRC

# three.js r111 as Debian's libjs-three installs it: the UMD build and the classic OrbitControls,
# bundled into every report page (MIT, its copyright file goes into the page too).
set(ROTOMILL_THREE_DIR /usr/share/javascript/three CACHE PATH "Directory of three.min.js (Debian libjs-three)")
set(ROTOMILL_THREE_COPYRIGHT /usr/share/doc/libjs-three/copyright CACHE FILEPATH "three.js copyright and license")
set(_three_js ${ROTOMILL_THREE_DIR}/three.min.js)
set(_orbit_js ${ROTOMILL_THREE_DIR}/examples/js/controls/OrbitControls.js)
foreach(_asset ${_three_js} ${_orbit_js} ${ROTOMILL_THREE_COPYRIGHT})
  if(NOT EXISTS ${_asset})
    message(FATAL_ERROR "${_asset} not found: install Debian's libjs-three (scripts/setup.sh)")
  endif()
endforeach()

add_executable(rotomill_embed report/embed_asset.cpp)
set(_page ${CMAKE_CURRENT_SOURCE_DIR}/report/page)
set(_assets_cpp ${CMAKE_CURRENT_BINARY_DIR}/report_assets.cpp)
add_custom_command(
  OUTPUT ${_assets_cpp}
  COMMAND rotomill_embed ${_assets_cpp}
          three_js=${_three_js} orbit_controls_js=${_orbit_js} three_copyright=${ROTOMILL_THREE_COPYRIGHT}
          report_js=${_page}/report.js report_css=${_page}/report.css
  DEPENDS rotomill_embed ${_three_js} ${_orbit_js} ${ROTOMILL_THREE_COPYRIGHT} ${_page}/report.js ${_page}/report.css
  COMMENT "Embedding three.js and the report page")

target_sources(rotomill PRIVATE
  report/plan_files.cpp
  report/display_mesh.cpp
  report/raster.cpp
  report/png.cpp
  report/images.cpp
  report/html.cpp
  report/report.cpp
  ${_assets_cpp})
target_link_libraries(rotomill PRIVATE meshoptimizer::meshoptimizer ZLIB::ZLIB)
