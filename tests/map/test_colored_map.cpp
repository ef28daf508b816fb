// The output map's voxel bookkeeping: the packed key set against std::set (insert, erase,
// contains, retain), its wrapping, and ColoredMap's first-point-per-voxel rule and forgetting.
#include <doctest/doctest.h>
#include <dlivo/map/colored_map.hpp>

#include <cmath>
#include <random>
#include <set>
#include <tuple>

using dlivo::VoxelKey;
using dlivo::map::detail::PackedVoxelSet;

namespace {
using KeySet = std::set<std::tuple<int, int, int>>;

std::tuple<int, int, int> as_tuple(const VoxelKey& k) {
  return {k.x, k.y, k.z};
}

// How far a retained set is from std::set filtering of its keys: the number of keys whose
// presence disagrees with `near`, plus one if the sizes differ. Zero means retain was exact.
template <typename Near>
std::size_t retain_mismatches(const PackedVoxelSet& set, const KeySet& reference,
                              const VoxelKey& centre, const Near& near) {
  std::size_t kept = 0;
  std::size_t mismatches = 0;
  for (const auto& [x, y, z] : reference) {
    const bool keep = near(x - centre.x, y - centre.y, z - centre.z);
    mismatches += set.contains({x, y, z}) == keep ? 0 : 1;
    kept += keep ? 1 : 0;
  }
  return mismatches + (set.size() == kept ? 0 : 1);
}
}  // namespace

TEST_CASE("the packed voxel set behaves as a std::set of keys under random inserts and erases") {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> coord(-60, 60);
  PackedVoxelSet set;
  KeySet reference;
  for (int step = 0; step < 200000; ++step) {
    const VoxelKey k{coord(rng), coord(rng), coord(rng) / 4};
    const int op = static_cast<int>(rng() % 4);
    if (op < 2) {
      CHECK(set.insert(k) == reference.insert(as_tuple(k)).second);
    } else if (op == 2) {
      CHECK(set.erase(k) == (reference.erase(as_tuple(k)) == 1));
    } else {
      CHECK(set.contains(k) == (reference.count(as_tuple(k)) == 1));
    }
  }
  CHECK(set.size() == reference.size());
  for (const auto& [x, y, z] : reference) CHECK(set.contains({x, y, z}));
}

TEST_CASE("retain keeps the keys near a reference, also across the wrap") {
  PackedVoxelSet set;
  const std::int32_t far = (1 << 20) - 3;  // near the wrap of 21-bit coordinates
  for (int i = -5; i <= 5; ++i) {
    set.insert({far + i, 0, 0});  // straddles +2^20 / -2^20
    set.insert({i, i, -i});
  }
  REQUIRE(set.size() == 22);
  set.retain({far, 0, 0}, [](std::int64_t dx, std::int64_t dy, std::int64_t dz) {
    return dx * dx + dy * dy + dz * dz <= 9;  // offsets reach 2^20: square them in 64 bits
  });
  CHECK(set.size() == 7);
  for (int i = -3; i <= 3; ++i) CHECK(set.contains({far + i, 0, 0}));
  CHECK_FALSE(set.contains({0, 0, 0}));
  // Keys 2^21 voxels apart share a slot (documented aliasing).
  CHECK_FALSE(set.insert({far - (1 << 21), 0, 0}));
  CHECK(PackedVoxelSet::wrapped_offset(PackedVoxelSet::kMask, 0) == -1);
  CHECK(PackedVoxelSet::wrapped_offset(5, -3) == 8);
}

TEST_CASE("retain equals std::set filtering whether it forgets none, a few or most keys") {
  // Three radii: nothing forgotten (the table left as it is), a few keys forgotten (the keys
  // after the first of them placed again), most forgotten (the table then shrunk). Each must
  // leave exactly the reference's keys.
  for (const std::int64_t radius : {1000, 56, 20}) {
    CAPTURE(radius);
    std::mt19937 rng(11);
    std::uniform_int_distribution<int> coord(-40, 40);
    PackedVoxelSet set;
    KeySet reference;
    for (int i = 0; i < 20000; ++i) {
      const VoxelKey k{coord(rng), coord(rng), coord(rng)};
      set.insert(k);
      reference.insert(as_tuple(k));
    }
    const std::size_t bytes_before = set.memory_bytes();
    const VoxelKey centre{3, -2, 1};
    const auto near = [&](std::int64_t dx, std::int64_t dy, std::int64_t dz) {
      return dx * dx + dy * dy + dz * dz <= radius * radius;
    };
    set.retain(centre, near);
    CHECK(retain_mismatches(set, reference, centre, near) == 0);
    if (radius == 1000) CHECK(set.memory_bytes() == bytes_before);
    if (radius == 20) CHECK(set.memory_bytes() < bytes_before);
    // The set stays usable: forgotten keys insert again, kept ones do not.
    for (const auto& [x, y, z] : reference)
      CHECK(set.insert({x, y, z}) == !near(x - centre.x, y - centre.y, z - centre.z));
    CHECK(set.size() == reference.size());
  }
}

TEST_CASE(
    "the coloured map takes the first point of a voxel, frees it on forget, forgets far voxels") {
  dlivo::map::ColoredMapSettings s;
  s.voxel_size = 0.1;
  s.forget_radius = 5.0;
  s.sweep_every = 3;
  dlivo::map::ColoredMap map(s);
  CHECK(map.try_insert({0.01f, 0.01f, 0.01f}));
  CHECK_FALSE(map.try_insert({0.05f, 0.02f, 0.09f}));  // same voxel
  map.forget({0.05f, 0.05f, 0.05f});
  CHECK(map.try_insert({0.05f, 0.02f, 0.09f}));
  CHECK(map.try_insert({3.0f, 0.0f, 0.0f}));
  CHECK(map.try_insert({9.0f, 0.0f, 0.0f}));  // third insertion: a sweep is due
  map.maintain({0.0f, 0.0f, 0.0f});           // 9 m away: forgotten
  CHECK(map.voxels_in_memory() == 2);
  CHECK(map.try_insert({9.0f, 0.0f, 0.0f}));
  CHECK_FALSE(map.try_insert({3.01f, 0.0f, 0.0f}));
  CHECK(map.memory_bytes() >= 8 * map.voxels_in_memory());
}

TEST_CASE("the coloured map sweeps once the insertions reach a share of its voxels") {
  dlivo::map::ColoredMapSettings s;
  s.voxel_size = 0.1;
  s.forget_radius = 5.0;
  s.sweep_every = 1;
  s.sweep_share = 0.5;
  dlivo::map::ColoredMap map(s);
  for (int i = 0; i < 8; ++i) CHECK(map.try_insert({0.05f + 0.1f * static_cast<float>(i), 0, 0}));
  map.maintain({0.0f, 0.0f, 0.0f});  // due since the first insertion: forgets nothing
  CHECK(map.voxels_in_memory() == 8);
  const auto far = [](int i) {
    return Eigen::Vector3f(9.05f, 0.05f + 0.1f * static_cast<float>(i), 0);
  };
  CHECK(map.try_insert(far(0)));  // 1 insertion, 9 voxels: not due
  map.maintain({0.0f, 0.0f, 0.0f});
  CHECK(map.voxels_in_memory() == 9);
  for (int i = 1; i < 7; ++i) CHECK(map.try_insert(far(i)));  // 7 insertions, 15 voxels
  map.maintain({0.0f, 0.0f, 0.0f});
  CHECK(map.voxels_in_memory() == 15);
  CHECK(map.try_insert(far(7)));  // 8 insertions, 16 voxels: due
  map.maintain({0.0f, 0.0f, 0.0f});
  CHECK(map.voxels_in_memory() == 8);
}

TEST_CASE("the coloured map keeps a voxel exactly at the forget radius") {
  dlivo::map::ColoredMapSettings s;
  s.voxel_size = 0.1;
  s.forget_radius = 5.0;  // 50 voxels: offset (30, 40, 0) lies on it
  s.sweep_every = 1;
  dlivo::map::ColoredMap map(s);
  CHECK(map.try_insert({3.05f, 4.05f, 0.05f}));  // voxel (30, 40, 0)
  CHECK(map.try_insert({3.05f, 4.05f, 0.15f}));  // voxel (30, 40, 1): just beyond
  map.maintain({0.05f, 0.05f, 0.05f});           // voxel (0, 0, 0)
  CHECK(map.voxels_in_memory() == 1);
  CHECK_FALSE(map.try_insert({3.01f, 4.01f, 0.01f}));  // (30, 40, 0) still held
  CHECK(map.try_insert({3.01f, 4.01f, 0.11f}));        // (30, 40, 1) was forgotten
}

TEST_CASE("retain equals std::set filtering on many small, crowded tables") {
  // Small tables near their load limit: probe runs often wrap past the table's end, the case
  // the in-place pass must start after an empty slot for.
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> coord(-6, 6);
  for (int trial = 0; trial < 300; ++trial) {
    CAPTURE(trial);
    PackedVoxelSet set;
    KeySet reference;
    const int n = 5 + trial % 60;
    for (int i = 0; i < n; ++i) {
      const VoxelKey k{coord(rng), coord(rng), coord(rng)};
      set.insert(k);
      reference.insert(as_tuple(k));
    }
    const VoxelKey centre{coord(rng), coord(rng), coord(rng)};
    const std::int64_t r2 = trial % 7 * 12;
    const auto near = [&](std::int64_t dx, std::int64_t dy, std::int64_t dz) {
      return dx * dx + dy * dy + dz * dz <= r2;
    };
    set.retain(centre, near);
    REQUIRE(retain_mismatches(set, reference, centre, near) == 0);
  }
}

TEST_CASE("the coloured map rejects settings it cannot sweep with") {
  dlivo::map::ColoredMapSettings s;
  s.forget_radius = std::nan("");
  CHECK_THROWS_AS(dlivo::map::ColoredMap{s}, dlivo::Error);
  s.forget_radius = 0.0;
  CHECK_THROWS_AS(dlivo::map::ColoredMap{s}, dlivo::Error);
  s.forget_radius = 100.0;
  s.sweep_share = -0.1;
  CHECK_THROWS_AS(dlivo::map::ColoredMap{s}, dlivo::Error);
}
