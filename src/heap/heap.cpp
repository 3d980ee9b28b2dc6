// SPDX-License-Identifier: GPL-3.0-or-later
// The programs' heap policy (rotomill/heap.h).
#include "rotomill/heap.h"

#include <malloc.h>

#ifdef ROTOMILL_WITH_TCMALLOC
#include <gperftools/malloc_extension.h>
#include <sys/mman.h>

#include <cstdint>
#include <mutex>
#include <new>
#endif

namespace rotomill {

#ifdef ROTOMILL_WITH_TCMALLOC
namespace {

constexpr std::size_t kHugePage = std::size_t{2} << 20;  // bytes: an x86-64 transparent huge page
constexpr std::size_t kReservation = std::size_t{1} << 30;  // bytes of address space reserved at a time

// Hands tcmalloc its memory from large reservations the kernel may back with transparent huge
// pages (madvise mode, the Debian default). Address space is only reserved: pages cost nothing
// until touched, and then one fault zeroes 2 MiB instead of 512 faults of 4 KiB each.
class HugePageSystemAllocator final : public SysAllocator {
 public:
  explicit HugePageSystemAllocator(SysAllocator* fallback) : fallback_(fallback) {}

  void* Alloc(std::size_t size, std::size_t* actual_size, std::size_t alignment) override {
    std::lock_guard<std::mutex> lock(mutex_);
    alignment = alignment < 4096 ? 4096 : alignment;
    std::uintptr_t start = align_up(next_, alignment);
    if (next_ == 0 || start > end_ || size > end_ - start) {
      if (!reserve(size + alignment)) return fallback_ ? fallback_->Alloc(size, actual_size, alignment) : nullptr;
      start = align_up(next_, alignment);
    }
    next_ = start + size;
    if (actual_size) *actual_size = size;
    return reinterpret_cast<void*>(start);
  }

 private:
  static std::uintptr_t align_up(std::uintptr_t p, std::size_t a) { return (p + a - 1) & ~std::uintptr_t(a - 1); }

  // A new reservation of at least `bytes`, huge-page aligned; the rest of the old one is dropped
  // (at most one request's worth of address space, never touched).
  bool reserve(std::size_t bytes) {
    const std::size_t length = bytes > kReservation ? align_up(bytes, kHugePage) : kReservation;
    void* mapped = mmap(nullptr, length + kHugePage, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
    if (mapped == MAP_FAILED) return false;
    const std::uintptr_t base = align_up(reinterpret_cast<std::uintptr_t>(mapped), kHugePage);
    madvise(reinterpret_cast<void*>(base), length, MADV_HUGEPAGE);  // refused where THP is off: 4 KiB pages then
    next_ = base;
    end_ = base + length;
    return true;
  }

  SysAllocator* fallback_;
  std::mutex mutex_;
  std::uintptr_t next_ = 0, end_ = 0;
};

}  // namespace
#endif

void configure_heap() {
  // glibc's malloc (the sanitizer builds): keep freed blocks for reuse.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);   // bytes: larger blocks only come straight from the kernel
  mallopt(M_TRIM_THRESHOLD, 1024 << 20);  // bytes of free heap top kept before any is returned
#ifdef ROTOMILL_WITH_TCMALLOC
  MallocExtension* tcmalloc = MallocExtension::instance();
  // Never destroyed: tcmalloc may ask for memory until the process ends.
  alignas(HugePageSystemAllocator) static unsigned char storage[sizeof(HugePageSystemAllocator)];
  static HugePageSystemAllocator* const huge = new (storage) HugePageSystemAllocator(tcmalloc->GetSystemAllocator());
  tcmalloc->SetSystemAllocator(huge);
  // Freed spans stay mapped: returning them would split the huge pages and fault them in again.
  tcmalloc->SetMemoryReleaseRate(0.0);
#endif
}

}  // namespace rotomill
