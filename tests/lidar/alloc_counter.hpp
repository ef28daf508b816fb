// Test fixture: counts heap allocations while an AllocationCounter lives. The replacement of
// the global operator new is compiled in the one translation unit of a test executable that
// defines DLIVO_TEST_COUNT_ALLOCATIONS before including this header.
#pragma once

#include <atomic>
#include <cstdlib>
#include <new>

namespace dlivo::test {
inline std::atomic<bool> g_count_allocations{false};
inline std::atomic<long> g_allocations{0};

/// Counts the allocations made during its lifetime.
struct AllocationCounter {
  AllocationCounter() {
    g_allocations = 0;
    g_count_allocations = true;
  }
  ~AllocationCounter() { g_count_allocations = false; }
  long count() const { return g_allocations.load(); }
};
}  // namespace dlivo::test

#ifdef DLIVO_TEST_COUNT_ALLOCATIONS
// Not inlined: where GCC sees malloc and free inside inlined replacements, it reports a
// (false) mismatch of allocation and deallocation functions.
[[gnu::noinline]] void* operator new(std::size_t size) {
  if (dlivo::test::g_count_allocations) ++dlivo::test::g_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void operator delete(void* p) noexcept {
  std::free(p);
}
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
// The aligned forms: the large tables (core/large_table_allocator.hpp) come from them.
[[gnu::noinline]] void* operator new(std::size_t size, std::align_val_t align) {
  if (dlivo::test::g_count_allocations) ++dlivo::test::g_allocations;
  void* p = nullptr;
  if (posix_memalign(&p, static_cast<std::size_t>(align), size == 0 ? 1 : size) == 0) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
[[gnu::noinline]] void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}
#endif
