// Morton (z-order) codes of voxel keys and an LSD radix sort of (code, index) pairs: groups the
// points of one voxel together and orders voxels so that neighbours in space are neighbours
// in memory, in linear time.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/core/voxel_key.hpp>

namespace dlivo::search::detail {

/// Spread the low 21 bits of v so that bit i moves to bit 3 i.
inline std::uint64_t spread_bits_3d(std::uint64_t v) {
  v &= 0x1fffffull;
  v = (v | v << 32) & 0x1f00000000ffffull;
  v = (v | v << 16) & 0x1f0000ff0000ffull;
  v = (v | v << 8) & 0x100f00f00f00f00full;
  v = (v | v << 4) & 0x10c30c30c30c30c3ull;
  v = (v | v << 2) & 0x1249249249249249ull;
  return v;
}

/// Morton code of key - origin (each offset must lie in [0, 2^21)).
inline std::uint64_t morton_code(const VoxelKey& key, const VoxelKey& origin) {
  return spread_bits_3d(static_cast<std::uint64_t>(static_cast<std::int64_t>(key.x) - origin.x)) |
         spread_bits_3d(static_cast<std::uint64_t>(static_cast<std::int64_t>(key.y) - origin.y))
             << 1 |
         spread_bits_3d(static_cast<std::uint64_t>(static_cast<std::int64_t>(key.z) - origin.z))
             << 2;
}

/// Stable LSD radix sort of (code, payload) pairs by code, 8 bits per pass, skipping the
/// passes above the highest set bit. Buffers are kept between calls.
class RadixSorter {
 public:
  struct Item {
    std::uint64_t code;
    std::uint32_t payload;
  };

  std::vector<Item>& items() { return items_; }

  void sort() {
    std::uint64_t all = 0;
    for (const Item& it : items_) all |= it.code;
    tmp_.resize(items_.size());
    for (int shift = 0; shift < 64 && (all >> shift) != 0; shift += 8) {
      std::size_t count[257] = {};
      for (const Item& it : items_) ++count[((it.code >> shift) & 0xff) + 1];
      for (int b = 0; b < 256; ++b) count[b + 1] += count[b];
      for (const Item& it : items_) tmp_[count[(it.code >> shift) & 0xff]++] = it;
      items_.swap(tmp_);
    }
  }

 private:
  std::vector<Item> items_, tmp_;
};

/// Sort the indices 0..n by the Morton code of key_of(i) relative to the lowest key: after it,
/// sorter.items()[j].payload is the j-th index in z-order, equal keys adjacent and in input
/// order (the sort is stable). `what` names the caller in the error for keys spanning more
/// than 2^21 voxels along an axis.
template <typename KeyOf>
void morton_sort(std::size_t n, KeyOf&& key_of, RadixSorter& sorter, const char* what) {
  auto& items = sorter.items();
  items.resize(n);
  if (n == 0) return;
  constexpr std::int32_t kMax = std::numeric_limits<std::int32_t>::max();
  VoxelKey lo{kMax, kMax, kMax}, hi{-kMax, -kMax, -kMax};
  for (std::size_t i = 0; i < n; ++i) {
    const VoxelKey k = key_of(i);
    lo = {std::min(lo.x, k.x), std::min(lo.y, k.y), std::min(lo.z, k.z)};
    hi = {std::max(hi.x, k.x), std::max(hi.y, k.y), std::max(hi.z, k.z)};
  }
  constexpr std::int64_t kSpan = std::int64_t{1} << 21;
  DLIVO_ENSURE(std::int64_t{hi.x} - lo.x < kSpan && std::int64_t{hi.y} - lo.y < kSpan &&
                   std::int64_t{hi.z} - lo.z < kSpan,
               std::string(what) + ": the keys span more than 2^21 voxels along an axis");
  for (std::size_t i = 0; i < n; ++i)
    items[i] = {morton_code(key_of(i), lo), static_cast<std::uint32_t>(i)};
  sorter.sort();
}

}  // namespace dlivo::search::detail
