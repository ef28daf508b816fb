// TimedVoxelGrid: batches in, oldest and newest batches out, contents always equal to the
// multiset of points of the live batches.
#include <doctest/doctest.h>
#include <dlivo/search/timed_voxel_grid.hpp>

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <random>
#include <tuple>
#include <vector>

using dlivo::search::TimedPoint;
using dlivo::search::TimedVoxelGrid;

namespace {
std::vector<std::tuple<float, float, float, float>> sorted_contents(const TimedVoxelGrid& g) {
  std::vector<std::tuple<float, float, float, float>> out;
  g.for_each_point([&](const TimedPoint& p) { out.emplace_back(p.x, p.y, p.z, p.t); });
  std::sort(out.begin(), out.end());
  return out;
}
std::vector<std::tuple<float, float, float, float>> sorted_reference(
    const std::deque<std::vector<TimedPoint>>& batches) {
  std::vector<std::tuple<float, float, float, float>> out;
  for (const auto& b : batches)
    for (const TimedPoint& p : b) out.emplace_back(p.x, p.y, p.z, p.t);
  std::sort(out.begin(), out.end());
  return out;
}

// Every voxel's points in ring order, by voxel key: what a search or an occupancy walk reads.
std::map<std::tuple<int, int, int>, std::vector<std::tuple<float, float, float, float>>>
ordered_contents(const TimedVoxelGrid& g) {
  std::map<std::tuple<int, int, int>, std::vector<std::tuple<float, float, float, float>>> out;
  std::vector<dlivo::VoxelKey> keys;
  g.for_each_point([&](const TimedPoint& p) {
    keys.push_back(dlivo::search::voxel_of(p.x, p.y, p.z, g.inv_voxel_size()));
  });
  for (const dlivo::VoxelKey& k : keys) {
    auto& pts = out[{k.x, k.y, k.z}];
    if (!pts.empty()) continue;
    g.for_each_in_voxel(k, [&](const TimedPoint& p) { pts.emplace_back(p.x, p.y, p.z, p.t); });
  }
  return out;
}

// Whether every coarse block's mask marks exactly its voxels that hold points, over the keys
// of the box [lo, hi]^3 (the search skips a voxel whose bit is clear without looking it up).
bool block_masks_match(const TimedVoxelGrid& g, int lo, int hi) {
  for (int z = lo; z <= hi; ++z)
    for (int y = lo; y <= hi; ++y)
      for (int x = lo; x <= hi; ++x) {
        const dlivo::VoxelKey k{x, y, z};
        const bool marked = (g.block_mask(k) & TimedVoxelGrid::bit_in_block(k)) != 0;
        if (marked != (g.voxel_count(k) > 0)) return false;
      }
  return true;
}
}  // namespace

TEST_CASE("timed voxel grid holds exactly the live batches under push, expire and retract") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::uniform_int_distribution<int> size(0, 300);
  std::uniform_int_distribution<int> action(0, 9);
  TimedVoxelGrid grid(0.2f);
  std::deque<std::vector<TimedPoint>> live;
  float t = 0.0f;
  for (int step = 0; step < 400; ++step) {
    const int a = action(rng);
    if (a < 5 || live.empty()) {
      std::vector<TimedPoint> batch(static_cast<std::size_t>(size(rng)));
      // Runs of points in one voxel, as a scan produces, and scattered ones.
      for (std::size_t i = 0; i < batch.size(); ++i) {
        const float cx = u(rng), cy = u(rng), cz = u(rng);
        batch[i] = {cx, cy, cz, t};
        if (i + 1 < batch.size() && action(rng) < 5) {
          batch[i + 1] = {cx + 0.01f, cy, cz, t};
          ++i;
        }
      }
      grid.insert_batch(batch.data(), batch.size());
      live.push_back(batch);
      t += 0.1f;
    } else if (a < 8) {
      grid.pop_oldest_batch();
      live.pop_front();
    } else {
      grid.pop_newest_batch();
      live.pop_back();
    }
    REQUIRE(grid.num_batches() == live.size());
    std::size_t n = 0;
    for (const auto& b : live) n += b.size();
    REQUIRE(grid.num_points() == n);
    if (step % 20 == 0) {
      REQUIRE(sorted_contents(grid) == sorted_reference(live));
      REQUIRE(block_masks_match(grid, -7, 6));  // points lie in voxels -5 .. 4
    }
  }
  CHECK(block_masks_match(grid, -7, 6));
  CHECK(sorted_contents(grid) == sorted_reference(live));
  grid.clear();
  CHECK(grid.num_points() == 0);
  CHECK(grid.num_voxels() == 0);
  CHECK(grid.block_mask({0, 0, 0}) == 0u);
}

TEST_CASE("timed voxel grid keeps points of a voxel in insertion order and shifts times") {
  TimedVoxelGrid grid(1.0f);
  for (int b = 0; b < 5; ++b) {
    std::vector<TimedPoint> batch;
    for (int i = 0; i < 7; ++i) batch.push_back({0.5f, 0.5f, 0.5f, static_cast<float>(b * 10 + i)});
    grid.insert_batch(batch.data(), batch.size());
  }
  grid.pop_oldest_batch();
  std::vector<float> times;
  grid.for_each_in_voxel({0, 0, 0}, [&](const TimedPoint& p) { times.push_back(p.t); });
  REQUIRE(times.size() == 28);
  CHECK(std::is_sorted(times.begin(), times.end()));
  CHECK(times.front() == 10.0f);
  grid.shift_times(10.0f);
  times.clear();
  grid.for_each_in_voxel({0, 0, 0}, [&](const TimedPoint& p) { times.push_back(p.t); });
  CHECK(times.front() == 0.0f);
  CHECK(times.back() == 36.0f);
  CHECK(grid.voxel_count({0, 0, 0}) == 28);
  CHECK(grid.voxel_count({1, 0, 0}) == 0);
}

TEST_CASE("timed voxel grid rejects misuse") {
  TimedVoxelGrid grid(0.1f);
  CHECK_THROWS_AS(grid.pop_oldest_batch(), dlivo::Error);
  CHECK_THROWS_AS(grid.pop_newest_batch(), dlivo::Error);
  const TimedPoint p{0, 0, 0, 0};
  grid.insert_batch(&p, 1);
  CHECK_THROWS_AS(grid.set_voxel_size(0.2f), dlivo::Error);
  CHECK_THROWS_AS(dlivo::search::TimedVoxelGrid(0.0f), dlivo::Error);
}

TEST_CASE("moving the newest batch leaves the grid as retracting and re-inserting it does") {
  // The reference pops the newest batch and inserts the moved points; the grid under test
  // moves them in place. Small rigid moves of clustered points (a scan's surfaces): most
  // points stay in their voxel, some cross into a neighbour, some into an empty voxel, and
  // some voxels lose all their points.
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::uniform_int_distribution<int> size(0, 400);
  std::uniform_int_distribution<int> action(0, 9);
  TimedVoxelGrid moved(0.2f), reference(0.2f);
  std::deque<std::vector<TimedPoint>> live;
  float t = 0.0f;
  int moves = 0, crossings = 0;
  for (int step = 0; step < 300; ++step) {
    const int a = action(rng);
    if (a < 4 || live.empty()) {
      std::vector<TimedPoint> batch(static_cast<std::size_t>(size(rng)));
      for (std::size_t i = 0; i < batch.size(); ++i) {
        const float cx = u(rng), cy = u(rng), cz = u(rng);
        const std::size_t run = std::min<std::size_t>(batch.size() - i, 1 + rng() % 12);
        for (std::size_t j = 0; j < run; ++j)
          batch[i + j] = {cx + 0.01f * static_cast<float>(j), cy, cz,
                          t + 1e-3f * static_cast<float>(i + j)};
        i += run - 1;
      }
      moved.insert_batch(batch.data(), batch.size());
      reference.insert_batch(batch.data(), batch.size());
      live.push_back(batch);
      t += 0.1f;
    } else if (a < 6) {
      moved.pop_oldest_batch();
      reference.pop_oldest_batch();
      live.pop_front();
    } else {
      // A rotation of up to 0.03 rad about z and a shift of up to 3 cm (voxels are 20 cm).
      const float angle = 0.03f * u(rng), dx = 0.03f * u(rng), dy = 0.03f * u(rng),
                  dz = 0.03f * u(rng);
      std::vector<TimedPoint>& batch = live.back();
      for (TimedPoint& p : batch) {
        const auto before = dlivo::search::voxel_of(p.x, p.y, p.z, moved.inv_voxel_size());
        const float x = std::cos(angle) * p.x - std::sin(angle) * p.y + dx;
        const float y = std::sin(angle) * p.x + std::cos(angle) * p.y + dy;
        p = {x, y, p.z + dz, p.t};
        crossings += dlivo::search::voxel_of(p.x, p.y, p.z, moved.inv_voxel_size()) != before;
      }
      moved.move_newest_batch(batch.data(), batch.size());
      reference.pop_newest_batch();
      reference.insert_batch(batch.data(), batch.size());
      ++moves;
    }
    REQUIRE(moved.num_batches() == live.size());
    REQUIRE(moved.num_points() == reference.num_points());
    REQUIRE(moved.num_voxels() == reference.num_voxels());
    REQUIRE(ordered_contents(moved) == ordered_contents(reference));
    REQUIRE(block_masks_match(moved, -8, 7));
  }
  CHECK(moves > 50);
  CHECK(crossings > 500);            // the merge path, not only the in-place one
  while (moved.num_batches() > 0) {  // every batch's runs still name its points
    moved.pop_oldest_batch();
    reference.pop_oldest_batch();
    REQUIRE(ordered_contents(moved) == ordered_contents(reference));
  }
  CHECK(moved.num_points() == 0);
  CHECK(moved.num_voxels() == 0);
}
