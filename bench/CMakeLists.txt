# SPDX-License-Identifier: GPL-3.0-or-later
add_executable(rotomill_bench bench_stages.cpp)
target_link_libraries(rotomill_bench PRIVATE rotomill::rotomill ${ROTOMILL_ALLOCATOR})
target_compile_definitions(rotomill_bench PRIVATE ROTOMILL_SHARED_MODELS_DIR="${PROJECT_SOURCE_DIR}/../shared/models")
add_executable(rotomill_bench_simulation bench_simulation.cpp)
target_link_libraries(rotomill_bench_simulation PRIVATE rotomill::rotomill ${ROTOMILL_ALLOCATOR})
target_compile_definitions(rotomill_bench_simulation PRIVATE ROTOMILL_SHARED_MODELS_DIR="${PROJECT_SOURCE_DIR}/../shared/models")
