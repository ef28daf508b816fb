// prefetch(): a cache hint that the optimiser cannot drop.
//
// Neighbour search and voxel-set lookups are bound by memory latency; fetching the hash slots
// of a batch of keys before reading them overlaps their cache misses. GCC 12 at -O2 and -O3
// deletes __builtin_prefetch whose address is computed from a hashed index (the slot of a
// key), which is exactly the case here, so on x86 with GCC or Clang the instruction is issued
// through asm volatile, which the compiler must keep. Elsewhere the builtin (or nothing).
#pragma once

namespace dlivo {

/// Hint the cache to fetch the line holding *p for reading. p must point into a live object
/// (the hint itself never faults, but the asm operand names the byte).
inline void prefetch(const void* p) {
#if (defined(__GNUC__) || defined(__clang__)) && (defined(__x86_64__) || defined(__i386__))
  asm volatile("prefetcht0 %0" : : "m"(*static_cast<const char*>(p)));
#elif defined(__GNUC__) || defined(__clang__)
  __builtin_prefetch(p);
#else
  (void)p;
#endif
}

}  // namespace dlivo
