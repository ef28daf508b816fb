// VoxelHashMap: an open-addressing hash map from VoxelKey to a small value, the index under
// every voxel structure of the search and dynamic areas.
//
// Why not std::unordered_map: the per-frame structures insert and look up tens of thousands
// of keys; a node-based map allocates per key and chases pointers. Linear probing over one
// flat array, with backward-shift deletion (no tombstones), keeps lookups to one or two cache
// lines and never allocates once the table has grown to its working size.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/core/large_table_allocator.hpp>
#include <dlivo/core/prefetch.hpp>
#include <dlivo/core/voxel_key.hpp>

namespace dlivo::search {

namespace detail {
/// Voxel coordinate reserved to mark an empty slot: floor(x / size) never reaches it for any
/// finite point closer than 2^31 voxels to the origin.
constexpr std::int32_t kEmptyVoxelCoordinate = std::numeric_limits<std::int32_t>::min();

/// 64-bit mix of the three coordinates (the murmur3 finaliser): linear probing needs every
/// bit of the key to reach the low bits of the hash, which the xor-of-primes hash does not.
inline std::uint64_t mix_voxel_key(const VoxelKey& k) {
  std::uint64_t h = static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.x));
  h = h * 0x9E3779B97F4A7C15ull ^ static_cast<std::uint32_t>(k.y);
  h = h * 0x9E3779B97F4A7C15ull ^ static_cast<std::uint32_t>(k.z);
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdull;
  h ^= h >> 33;
  h *= 0xc4ceb9fe1a85ec53ull;
  h ^= h >> 33;
  return h;
}

/// floor(v * inv_size) as an int32 without a libm call; both insertion and lookup of every
/// voxel structure here go through this one function so they agree on boundary points.
inline std::int32_t floor_to_voxel(float v, float inv_size) {
  const float x = v * inv_size;
  const auto i = static_cast<std::int32_t>(x);
  return i - static_cast<std::int32_t>(x < static_cast<float>(i));
}
}  // namespace detail

/// The voxel of edge `1 / inv_size` holding (x, y, z); see detail::floor_to_voxel.
inline VoxelKey voxel_of(float x, float y, float z, float inv_size) {
  return {detail::floor_to_voxel(x, inv_size), detail::floor_to_voxel(y, inv_size),
          detail::floor_to_voxel(z, inv_size)};
}

/// Open-addressing map VoxelKey -> Value (a trivially copyable value such as an index).
/// Load factor stays at or below one half; the table doubles when it would exceed it.
template <typename Value>
class VoxelHashMap {
  static_assert(std::is_trivially_copyable_v<Value>,
                "VoxelHashMap stores its values in a flat array it moves with memcpy-like "
                "copies: the Value type must be trivially copyable (an index, a small POD).");

 public:
  explicit VoxelHashMap(std::size_t expected_keys = 0) { reserve(expected_keys); }

  /// Make room for `keys` keys without growing again.
  void reserve(std::size_t keys) {
    std::size_t capacity = 16;
    while (capacity < 2 * keys) capacity *= 2;
    if (capacity > slots_.size()) rehash(capacity);
  }

  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  std::size_t capacity() const { return slots_.size(); }

  /// Remove every key, keeping the table's memory.
  void clear() {
    if (size_ == 0) return;
    for (Slot& s : slots_) s.key.x = detail::kEmptyVoxelCoordinate;
    size_ = 0;
  }

  Value* find(const VoxelKey& key) {
    const std::size_t i = locate(key);
    return is_empty(slots_[i]) ? nullptr : &slots_[i].value;
  }
  const Value* find(const VoxelKey& key) const {
    const std::size_t i = locate(key);
    return is_empty(slots_[i]) ? nullptr : &slots_[i].value;
  }

  /// Hint the cache to fetch the slot where a lookup of key starts (core/prefetch.hpp): issue
  /// it for a batch of keys before looking them up, so that their cache misses overlap.
  void prefetch(const VoxelKey& key) const {
    dlivo::prefetch(&slots_[detail::mix_voxel_key(key) & (slots_.size() - 1)]);
  }

  /// Insert (key, value) if key is absent. Returns the stored value and whether it was
  /// inserted. The pointer stays valid until the next insertion or erase.
  std::pair<Value*, bool> try_emplace(const VoxelKey& key, const Value& value) {
    DLIVO_ENSURE(key.x != detail::kEmptyVoxelCoordinate,
                 "VoxelHashMap: voxel x coordinate INT32_MIN is reserved (point too far away)");
    if (2 * (size_ + 1) > slots_.size()) rehash(slots_.size() * 2);
    const std::size_t i = locate(key);
    if (!is_empty(slots_[i])) return {&slots_[i].value, false};
    slots_[i].key = key;
    slots_[i].value = value;
    ++size_;
    return {&slots_[i].value, true};
  }

  /// Remove key; returns whether it was present. Backward-shift deletion: later members of
  /// the probe run move up so lookups never need tombstones.
  bool erase(const VoxelKey& key) {
    std::size_t hole = locate(key);
    if (is_empty(slots_[hole])) return false;
    const std::size_t mask = slots_.size() - 1;
    std::size_t j = hole;
    for (;;) {
      j = (j + 1) & mask;
      if (is_empty(slots_[j])) break;
      const std::size_t home = detail::mix_voxel_key(slots_[j].key) & mask;
      // Slot j may fill the hole only if its home does not lie cyclically in (hole, j].
      const bool home_in_range =
          hole <= j ? (hole < home && home <= j) : (hole < home || home <= j);
      if (!home_in_range) {
        slots_[hole] = slots_[j];
        hole = j;
      }
    }
    slots_[hole].key.x = detail::kEmptyVoxelCoordinate;
    --size_;
    return true;
  }

  /// Visit every (key, value). The map must not change during the visit.
  template <typename F>
  void for_each(F&& f) const {
    for (const Slot& s : slots_)
      if (!is_empty(s)) f(s.key, s.value);
  }

 private:
  struct Slot {
    VoxelKey key{detail::kEmptyVoxelCoordinate, 0, 0};
    Value value{};
  };

  static bool is_empty(const Slot& s) { return s.key.x == detail::kEmptyVoxelCoordinate; }

  /// The slot holding key, or the empty slot where it would go.
  std::size_t locate(const VoxelKey& key) const {
    const std::size_t mask = slots_.size() - 1;
    std::size_t i = detail::mix_voxel_key(key) & mask;
    while (!is_empty(slots_[i]) && slots_[i].key != key) i = (i + 1) & mask;
    return i;
  }

  void rehash(std::size_t capacity) {
    LargeVector<Slot> old;
    old.swap(slots_);
    slots_.assign(capacity, Slot{});
    size_ = 0;
    const std::size_t mask = capacity - 1;
    for (const Slot& s : old) {
      if (is_empty(s)) continue;
      std::size_t i = detail::mix_voxel_key(s.key) & mask;
      while (!is_empty(slots_[i])) i = (i + 1) & mask;
      slots_[i] = s;
      ++size_;
    }
  }

  LargeVector<Slot> slots_ = LargeVector<Slot>(16);
  std::size_t size_ = 0;
};

}  // namespace dlivo::search
