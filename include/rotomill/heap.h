// SPDX-License-Identifier: GPL-3.0-or-later
// The heap's policy for the programs (the CLI and the benchmarks). The planning makes and frees
// height maps, voxel grids, meshes and factorisations of 5-60 MB many times over, and on a
// virtual machine a page fault costs several microseconds: first touching 4 KiB pages costs
// about 2 ms per MB, a whole plan's 0.2-0.4 s. So freed memory is kept for reuse, and with
// tcmalloc (the programs' allocator) the heap grows in reservations the kernel may back with
// 2 MiB transparent huge pages (docs/scaling.md).
#pragma once

namespace rotomill {

// Call first thing in main, before the threads start. Only the programs call it: a library
// must not change its host's heap.
void configure_heap();

}  // namespace rotomill
