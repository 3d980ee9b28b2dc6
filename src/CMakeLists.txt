# SPDX-License-Identifier: GPL-3.0-or-later
# Light translation units (no CGAL): compile fast.
add_library(rotomill
  io/read_mesh.cpp
  io/read_ply.cpp
  io/read_3mf.cpp
  io/write_mesh.cpp
  io/atomic_file.cpp
  mesh/geometry.cpp
  mesh/embree_scene.cpp
  mesh/topology.cpp
  mesh/edge_collapse.cpp
  mesh/validate.cpp
  prefilter/taubin.cpp
  prefilter/simplify.cpp
  prefilter/regularize.cpp
  visibility/visibility.cpp
  axis/axis_search.cpp
  axis/end_regions.cpp
  placement/placement.cpp
  saliency/curvature.cpp
  saliency/saliency.cpp
  saliency/user_saliency.cpp
  segmentation/segmentation.cpp
  charts/charts.cpp
  charts/chart_cleanup.cpp
  charts/chart_dissolve.cpp
  charts/chart_merge.cpp
  charts/chart_reaim.cpp
  charts/chart_rescue.cpp
  charts/boundary_smoothing.cpp
  charts/boundary_field.cpp
  charts/boundary_cut.cpp
  charts/boundary_topology.cpp
  details/detail_recovery.cpp
  details/block_ldlt.cpp
  details/distance_embree.cpp
  fabrication/keep_off_centroids.cpp
  fabrication/removal_heights.cpp
  fabrication/height_solid.cpp
  fabrication/ordering.cpp
  fabrication/frames.cpp
  fabrication/fabrication.cpp
  fabrication/stock_chain.cpp
  pipeline/progress.cpp
  pipeline/pipeline.cpp
  pipeline/plan_json.cpp
  pipeline/steps_output.cpp
  simulation/tool.cpp
  simulation/drop_cutter.cpp
  simulation/voxel_milling.cpp
  simulation/surface.cpp
  simulation/deviation.cpp
  simulation/verify_report.cpp
  simulation/gcode_simulation.cpp
  simulation/voxel_frames.cpp
  machine/tool_assembly.cpp
  machine/machine.cpp
  machine/machine_file.cpp
  toolpath/tool_maps.cpp
  toolpath/roughing.cpp
  toolpath/finishing.cpp
  toolpath/toolpath.cpp
  post/gcode_writer.cpp
  post/gcode_reader.cpp
  pipeline/programs.cpp
)
# CGAL-heavy translation units live in their own library so CGAL headers stay out of the rest.
add_library(rotomill_cgal OBJECT
  mesh/fill_holes_cgal.cpp
  mesh/self_intersections_cgal.cpp
  prefilter/remesh_cgal.cpp
  placement/convex_hull_cgal.cpp
  fabrication/boolean_cgal.cpp
  fabrication/local_boolean_cgal.cpp
  fabrication/corefine_clusters_cgal.cpp
  fabrication/float_rounding_cgal.cpp
  details/untangle_cgal.cpp
)
target_include_directories(rotomill_cgal PRIVATE ${PROJECT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rotomill_cgal PRIVATE CGAL::CGAL Eigen3::Eigen)
set_target_properties(rotomill_cgal PROPERTIES POSITION_INDEPENDENT_CODE ON)

target_sources(rotomill PRIVATE $<TARGET_OBJECTS:rotomill_cgal>)
# OpenVDB (the outer envelope of --repair) in its own translation unit as well.
add_library(rotomill_vdb OBJECT mesh/envelope_vdb.cpp)
target_include_directories(rotomill_vdb PRIVATE ${PROJECT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rotomill_vdb PRIVATE OpenVDB::openvdb Eigen3::Eigen)
set_target_properties(rotomill_vdb PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_sources(rotomill PRIVATE $<TARGET_OBJECTS:rotomill_vdb>)
add_library(rotomill::rotomill ALIAS rotomill)
target_include_directories(rotomill PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_include_directories(rotomill PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rotomill
  PUBLIC Eigen3::Eigen
  PRIVATE CGAL::CGAL TBB::tbb embree PkgConfig::MAXFLOW lib3mf::lib3mf nlohmann_json::nlohmann_json OpenVDB::openvdb)
target_compile_options(rotomill PRIVATE -Wall -Wextra -Wpedantic)
include(${CMAKE_CURRENT_SOURCE_DIR}/report/report.cmake)

# The programs' heap policy (rotomill/heap.h), linked by the CLI and the benchmarks only.
add_library(rotomill_heap STATIC heap/heap.cpp)
target_include_directories(rotomill_heap PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_compile_options(rotomill_heap PRIVATE -Wall -Wextra -Wpedantic)
if(TCMALLOC_MINIMAL_LIBRARY_FOUND)
  target_compile_definitions(rotomill_heap PRIVATE ROTOMILL_WITH_TCMALLOC)
  target_link_libraries(rotomill_heap PUBLIC ${TCMALLOC_MINIMAL_LIBRARY})
endif()
