// PackedVoxelSet: a set of voxel keys in 8 bytes each (21 bits per axis, wrapping), open
// addressing with linear probing. The output map keeps one key per 2 cm voxel it ever wrote,
// millions on a long run: a node-based std::unordered_set spends about 48 bytes on each,
// this table 11-23 (load 0.35-0.7).
//
// Keys wrap every 2^21 voxels per axis (42 km at 2 cm): two voxels that far apart share a
// slot. The output map forgets voxels beyond its forget radius (100 m), so both are never
// held at once unless the sensor travels 42 km between two sweeps.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <dlivo/core/large_table_allocator.hpp>
#include <dlivo/core/prefetch.hpp>
#include <dlivo/core/voxel_key.hpp>

namespace dlivo::map::detail {

class PackedVoxelSet {
 public:
  static constexpr int kBits = 21;
  static constexpr std::uint32_t kMask = (1u << kBits) - 1;

  static std::uint64_t pack(const VoxelKey& k) {
    return (std::uint64_t{static_cast<std::uint32_t>(k.x) & kMask} << (2 * kBits)) |
           (std::uint64_t{static_cast<std::uint32_t>(k.y) & kMask} << kBits) |
           std::uint64_t{static_cast<std::uint32_t>(k.z) & kMask};
  }
  /// Signed difference of a wrapped coordinate from a reference one, in (-2^20, 2^20].
  static std::int32_t wrapped_offset(std::uint32_t coordinate, std::int32_t reference) {
    const std::uint32_t d = (coordinate - static_cast<std::uint32_t>(reference)) & kMask;
    return d > (kMask >> 1) ? static_cast<std::int32_t>(d) - static_cast<std::int32_t>(kMask + 1)
                            : static_cast<std::int32_t>(d);
  }

  /// True when k was absent (and is now in the set).
  bool insert(const VoxelKey& k) {
    if (10 * (size_ + 1) > 7 * slots_.size()) rehash(2 * slots_.size());
    const std::uint64_t key = pack(k);
    std::size_t i = home(key);
    while (slots_[i] != kEmpty) {
      if (slots_[i] == key) return false;
      i = (i + 1) & (slots_.size() - 1);
    }
    slots_[i] = key;
    ++size_;
    return true;
  }

  bool contains(const VoxelKey& k) const { return slots_[locate(pack(k))] != kEmpty; }

  /// Start fetching the home slot of k: a table of millions of keys misses the cache on
  /// nearly every lookup, and fetches issued ahead overlap those misses. Only a hint; any
  /// later insert or rehash keeps it correct.
  void prefetch(const VoxelKey& k) const { dlivo::prefetch(slots_.data() + home(pack(k))); }

  /// Removes k; backward-shift deletion keeps probe runs unbroken without tombstones.
  bool erase(const VoxelKey& k) { return erase_packed(pack(k)); }

  /// Keeps the keys for which keep(dx, dy, dz) is true, where (dx, dy, dz) is the key's
  /// offset from `reference` in voxels, in one pass over the table in slot order. Slots are
  /// only read until the first forgotten key; from there every key is lifted out of its slot
  /// and placed again from its home, which lies behind it in the same probe run, so the
  /// writes follow the read position (a table of millions of keys, far beyond the caches,
  /// is streamed, not probed at random), and nothing is allocated. A table left mostly empty
  /// is then shrunk.
  template <typename Keep>
  void retain(const VoxelKey& reference, Keep&& keep) {
    const auto kept_key = [&](std::uint64_t key) {
      return keep(
          wrapped_offset(static_cast<std::uint32_t>(key >> (2 * kBits)) & kMask, reference.x),
          wrapped_offset(static_cast<std::uint32_t>(key >> kBits) & kMask, reference.y),
          wrapped_offset(static_cast<std::uint32_t>(key) & kMask, reference.z));
    };
    const std::size_t mask = slots_.size() - 1;
    // Start after an empty slot (the load is below 1): no probe run then wraps past the start,
    // and every key's home lies in the part already passed.
    std::size_t start = 0;
    while (slots_[start] != kEmpty) ++start;
    bool moving = false;
    for (std::size_t k = 1; k <= mask; ++k) {
      const std::size_t i = (start + k) & mask;
      const std::uint64_t key = slots_[i];
      if (key == kEmpty) continue;
      if (!kept_key(key)) {
        slots_[i] = kEmpty;
        --size_;
        moving = true;
      } else if (moving) {
        slots_[i] = kEmpty;
        --size_;
        place(key);
      }
    }
    if (40 * size_ < 7 * slots_.size() && slots_.size() > 16) rehash(capacity_for(size_));
  }

  std::size_t size() const { return size_; }
  std::size_t memory_bytes() const { return slots_.capacity() * sizeof(std::uint64_t); }

 private:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};  ///< never a packed key (63 bits)
  bool erase_packed(std::uint64_t key) {
    std::size_t hole = locate(key);
    if (slots_[hole] == kEmpty) return false;
    const std::size_t mask = slots_.size() - 1;
    for (std::size_t j = (hole + 1) & mask; slots_[j] != kEmpty; j = (j + 1) & mask) {
      const std::size_t h = home(slots_[j]);
      // Slot j may move into the hole only if its home does not lie cyclically in (hole, j].
      const bool stays = hole <= j ? (hole < h && h <= j) : (hole < h || h <= j);
      if (!stays) {
        slots_[hole] = slots_[j];
        hole = j;
      }
    }
    slots_[hole] = kEmpty;
    --size_;
    return true;
  }

  /// The smallest table that holds n keys at a load of at most 0.7.
  static std::size_t capacity_for(std::size_t n) {
    std::size_t capacity = 16;
    while (10 * n > 7 * capacity) capacity *= 2;
    return capacity;
  }

  std::size_t home(std::uint64_t key) const {
    // A multiply-xorshift mix: neighbouring voxels land far apart.
    key ^= key >> 31;
    key *= 0x9e3779b97f4a7c15ull;
    key ^= key >> 29;
    return static_cast<std::size_t>(key) & (slots_.size() - 1);
  }
  std::size_t locate(std::uint64_t key) const {
    std::size_t i = home(key);
    while (slots_[i] != kEmpty && slots_[i] != key) i = (i + 1) & (slots_.size() - 1);
    return i;
  }
  void place(std::uint64_t key) {
    std::size_t i = home(key);
    while (slots_[i] != kEmpty) i = (i + 1) & (slots_.size() - 1);
    slots_[i] = key;
    ++size_;
  }
  void rehash(std::size_t capacity) {
    LargeVector<std::uint64_t> old(capacity, kEmpty);
    old.swap(slots_);
    size_ = 0;
    for (const std::uint64_t key : old)
      if (key != kEmpty) place(key);
  }

  LargeVector<std::uint64_t> slots_ = LargeVector<std::uint64_t>(16, kEmpty);
  std::size_t size_ = 0;
};

}  // namespace dlivo::map::detail
