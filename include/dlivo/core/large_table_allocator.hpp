// LargeTableAllocator: the allocator of the big hash tables and point pools, which asks the
// kernel to back them with transparent huge pages.
//
// Why: a voxel hash of millions of slots is read at random, a cache miss per lookup by design.
// With 4 KiB pages nearly every such miss is a TLB miss as well, and every page faults the
// first time it is touched, which stalls the frame in which a table doubles. One 2 MiB page
// covers 512 small ones. Allocations smaller than a huge page, and systems without
// madvise(MADV_HUGEPAGE), get ordinary memory: only speed differs, never results.
#pragma once

#include <cstddef>
#include <new>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace dlivo {

namespace detail {
/// The huge page size of x86-64 and of 4 KiB-page AArch64; blocks from this size up are
/// aligned to it so that whole huge pages fit inside them.
constexpr std::size_t kHugePageBytes = std::size_t{2} << 20;

/// Only a hint: a kernel without transparent huge pages (or with them off) ignores it.
inline void advise_huge_pages(void* p, std::size_t bytes) noexcept {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  (void)madvise(p, bytes, MADV_HUGEPAGE);
#else
  (void)p;
  (void)bytes;
#endif
}
}  // namespace detail

template <class T>
struct LargeTableAllocator {
  static_assert(alignof(T) <= __STDCPP_DEFAULT_NEW_ALIGNMENT__,
                "LargeTableAllocator: over-aligned types are not supported (small blocks come "
                "from the plain operator new)");
  using value_type = T;

  LargeTableAllocator() noexcept = default;
  template <class U>
  LargeTableAllocator(const LargeTableAllocator<U>&) noexcept {}

  T* allocate(std::size_t n) {
    // n * sizeof(T) cannot overflow: std::vector checks n against max_size() first.
    const std::size_t bytes = n * sizeof(T);
    if (bytes < detail::kHugePageBytes) return static_cast<T*>(::operator new(bytes));
    void* p = ::operator new (bytes, std::align_val_t{detail::kHugePageBytes});
    detail::advise_huge_pages(p, bytes);
    return static_cast<T*>(p);
  }

  void deallocate(T* p, std::size_t n) noexcept {
    if (n * sizeof(T) < detail::kHugePageBytes)
      ::operator delete(p);
    else
      ::operator delete (p, std::align_val_t{detail::kHugePageBytes});
  }

  template <class U>
  bool operator==(const LargeTableAllocator<U>&) const noexcept {
    return true;
  }
  template <class U>
  bool operator!=(const LargeTableAllocator<U>&) const noexcept {
    return false;
  }
};

/// A std::vector whose buffer, once it reaches a huge page, is huge-page backed.
template <class T>
using LargeVector = std::vector<T, LargeTableAllocator<T>>;

}  // namespace dlivo
