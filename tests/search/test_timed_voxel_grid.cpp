// TimedVoxelGrid: batches in, oldest and newest batches out, contents always equal to the
// multiset of points of the live batches.
#include <doctest/doctest.h>
#include <dlivo/search/timed_voxel_grid.hpp>

#include <algorithm>
#include <deque>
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
