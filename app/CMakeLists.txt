# SPDX-License-Identifier: GPL-3.0-or-later
add_executable(rotomill_cli main.cpp interrupt.cpp)
set_target_properties(rotomill_cli PROPERTIES OUTPUT_NAME rotomill)
target_link_libraries(rotomill_cli PRIVATE rotomill::rotomill CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb ${ROTOMILL_ALLOCATOR})
target_compile_options(rotomill_cli PRIVATE -Wall -Wextra)
