// SPDX-License-Identifier: GPL-3.0-or-later
// The heap's policy for the programs (the CLI and the benchmarks): the planning makes and frees
// height maps and voxel grids of 5-60 MB many times over. glibc gives allocations above its
// mmap threshold (at most 32 MB) fresh pages from the kernel and returns them on free, and a
// page fault per 4 KiB page costs 0.2-0.3 s per plan on a virtual machine. Keeping freed memory
// for reuse removes most of them, for a few percent more peak memory.
#pragma once

#include <malloc.h>

namespace rotomill {

inline void keep_freed_memory() {
  mallopt(M_MMAP_THRESHOLD, 256 << 20);   // bytes: larger blocks only come straight from the kernel
  mallopt(M_TRIM_THRESHOLD, 1024 << 20);  // bytes of free heap top kept before any is returned
}

}  // namespace rotomill
