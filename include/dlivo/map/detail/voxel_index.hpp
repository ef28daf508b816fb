// The voxel-key -> slot index of the long-term map: open addressing with linear probing and
// backward-shift deletion, kept at most half full.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <dlivo/core/large_table_allocator.hpp>
#include <dlivo/core/voxel_key.hpp>
#include <dlivo/lidar/detail/voxel_hash.hpp>

namespace dlivo::map::detail {

class VoxelIndex {
 public:
  struct Entry {
    VoxelKey key;
    std::int32_t slot = -1;  ///< -1: empty
  };

  /// The slot stored for `key`, or -1.
  std::int32_t find(const VoxelKey& key) const {
    if (table_.empty()) return -1;
    const std::size_t mask = table_.size() - 1;
    for (std::size_t i = home(key);; i = (i + 1) & mask) {
      const Entry& e = table_[i];
      if (e.slot < 0) return -1;
      if (e.key == key) return e.slot;
    }
  }

  /// Stores a key that is not present; `count` is the number of keys after this one, used to
  /// keep the load at most 1/2 (the table doubles, which allocates, only while the map grows).
  void insert(const VoxelKey& key, std::int32_t slot, std::size_t count) {
    const std::size_t want = lidar::detail::next_power_of_two(2 * (count + 1));
    if (table_.size() < want) rehash(std::max<std::size_t>(want, 2 * table_.size()));
    put(key, slot);
  }

  /// Removes `key` if present. Backward-shift deletion pulls later entries of the probe run
  /// into the hole, so no tombstones accumulate and lookups stay short however often voxels
  /// are evicted.
  void erase(const VoxelKey& key) {
    if (table_.empty()) return;
    const std::size_t mask = table_.size() - 1;
    std::size_t i = home(key);
    for (;; i = (i + 1) & mask) {
      if (table_[i].slot < 0) return;  // not present
      if (table_[i].key == key) break;
    }
    for (std::size_t j = (i + 1) & mask; table_[j].slot >= 0; j = (j + 1) & mask) {
      const std::size_t h = home(table_[j].key);
      // the entry at j stays when its home lies cyclically in (i, j]
      const bool stays = (i <= j) ? (i < h && h <= j) : (i < h || h <= j);
      if (stays) continue;
      table_[i] = table_[j];
      i = j;
    }
    table_[i].slot = -1;
  }

  void clear() { table_.clear(); }
  std::size_t memory_bytes() const { return table_.capacity() * sizeof(Entry); }

 private:
  std::size_t home(const VoxelKey& key) const {
    return static_cast<std::size_t>(lidar::detail::mix_voxel_key(key)) & (table_.size() - 1);
  }
  void put(const VoxelKey& key, std::int32_t slot) {
    const std::size_t mask = table_.size() - 1;
    std::size_t i = home(key);
    while (table_[i].slot >= 0) i = (i + 1) & mask;
    table_[i] = {key, slot};
  }
  void rehash(std::size_t size) {
    LargeVector<Entry> old;
    old.swap(table_);
    table_.assign(size, Entry{});
    for (const Entry& e : old) {
      if (e.slot >= 0) put(e.key, e.slot);
    }
  }

  LargeVector<Entry> table_;
};

}  // namespace dlivo::map::detail
