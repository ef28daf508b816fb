// PointGrid: cells partition the unmasked points, radius queries equal brute force.
#include <doctest/doctest.h>
#include <dlivo/search/point_grid.hpp>

#include <algorithm>
#include <random>
#include <vector>

TEST_CASE("point grid cells partition the unmasked points and radius search is exact") {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  std::vector<Eigen::Vector3f> pts(5000);
  std::vector<std::uint8_t> mask(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    pts[i] = Eigen::Vector3f(u(rng), u(rng), 0.2f * u(rng));
    mask[i] = i % 7 == 0 ? 0 : 1;
  }
  dlivo::search::PointGrid grid;
  for (float cell : {0.1f, 0.37f}) {
    grid.build(pts.data(), pts.size(), cell, mask.data());
    std::vector<int> seen(pts.size(), 0);
    for (std::size_t c = 0; c < grid.num_cells(); ++c)
      for (const std::uint32_t* m = grid.cell_begin(c); m != grid.cell_end(c); ++m) {
        ++seen[*m];
        CHECK(grid.cell_of(*m) == static_cast<std::int32_t>(c));
        CHECK(dlivo::search::voxel_of(pts[*m].x(), pts[*m].y(), pts[*m].z(), 1.0f / cell) ==
              grid.cell_key(c));
      }
    for (std::size_t i = 0; i < pts.size(); ++i) REQUIRE(seen[i] == (mask[i] ? 1 : 0));
    for (int q = 0; q < 200; ++q) {
      const Eigen::Vector3f query(u(rng), u(rng), 0.2f * u(rng));
      const float r = 0.05f + 0.1f * static_cast<float>(q % 5);
      std::vector<std::uint32_t> got, ref;
      grid.for_each_in_radius(query, r, [&](std::uint32_t i, float) { got.push_back(i); });
      for (std::size_t i = 0; i < pts.size(); ++i)
        if (mask[i] && (pts[i] - query).squaredNorm() <= r * r)
          ref.push_back(static_cast<std::uint32_t>(i));
      std::sort(got.begin(), got.end());
      REQUIRE(got == ref);
    }
  }
}

TEST_CASE("any_cell_in_box asks about exactly the cells a radius search visits") {
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  std::vector<Eigen::Vector3f> pts(400);
  for (auto& p : pts) p = {u(rng), u(rng), u(rng)};
  dlivo::search::PointGrid grid;
  grid.build(pts.data(), pts.size(), 0.3f);
  for (int q = 0; q < 200; ++q) {
    const Eigen::Vector3f c(u(rng), u(rng), u(rng));
    const float r = 0.05f + 0.004f * static_cast<float>(q);
    // The cells of the points within r: a radius search finds them, so they must be asked.
    std::vector<std::size_t> needed;
    grid.for_each_in_radius(c, r, [&](std::uint32_t i, float) {
      needed.push_back(static_cast<std::size_t>(grid.cell_of(i)));
    });
    std::vector<std::size_t> asked;
    const bool any = grid.any_cell_in_box(c, r, [&](std::size_t cell) {
      asked.push_back(cell);
      return false;
    });
    CHECK_FALSE(any);
    for (const std::size_t cell : needed)
      CHECK(std::find(asked.begin(), asked.end(), cell) != asked.end());
    // Stops at the first cell the predicate accepts.
    if (!asked.empty()) {
      int calls = 0;
      CHECK(grid.any_cell_in_box(c, r, [&](std::size_t) { return ++calls > 0; }));
      CHECK(calls == 1);
    }
  }
}

TEST_CASE("a cell-filtered radius search finds exactly the in-radius points of admitted cells") {
  std::mt19937 rng(8);
  std::uniform_real_distribution<float> u(-1.5f, 1.5f);
  std::vector<Eigen::Vector3f> pts(3000);
  for (auto& p : pts) p = {u(rng), u(rng), 0.3f * u(rng)};
  dlivo::search::PointGrid grid;
  grid.build(pts.data(), pts.size(), 0.15f);
  for (int q = 0; q < 200; ++q) {
    const Eigen::Vector3f c(u(rng), u(rng), 0.3f * u(rng));
    const float r = 0.05f + 0.002f * static_cast<float>(q);
    const auto admitted = [&](std::size_t cell) {
      return (cell + static_cast<std::size_t>(q)) % 3 != 0;
    };
    std::vector<std::uint32_t> got, ref;
    grid.for_each_in_radius_of_cells(c, r, admitted,
                                     [&](std::uint32_t i, float d2, std::size_t cell) {
                                       CHECK(static_cast<std::int32_t>(cell) == grid.cell_of(i));
                                       CHECK(d2 == doctest::Approx((pts[i] - c).squaredNorm()));
                                       got.push_back(i);
                                     });
    for (std::size_t i = 0; i < pts.size(); ++i)
      if (admitted(static_cast<std::size_t>(grid.cell_of(i))) &&
          (pts[i] - c).squaredNorm() <= r * r)
        ref.push_back(static_cast<std::uint32_t>(i));
    std::sort(got.begin(), got.end());
    REQUIRE(got == ref);
  }
}

TEST_CASE("build_parent gives exactly the grid build() gives at twice the edge") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  std::uniform_int_distribution<int> step(-30, 30);
  const float cell = 0.2f;
  std::vector<Eigen::Vector3f> pts(6000);
  std::vector<std::uint8_t> mask(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    // A third of the points sit on voxel boundaries of every level (multiples of the edge),
    // where a key computed another way would first disagree.
    pts[i] = i % 3 == 0 ? Eigen::Vector3f(cell * static_cast<float>(step(rng)),
                                          cell * static_cast<float>(step(rng)), u(rng))
                        : Eigen::Vector3f(u(rng), u(rng), u(rng));
    mask[i] = i % 5 == 0 ? 0 : 1;
  }
  dlivo::search::PointGrid fine, parent, grandparent, ref;
  fine.build(pts.data(), pts.size(), cell, mask.data());
  parent.build_parent(fine);
  grandparent.build_parent(parent);
  auto same = [&](const dlivo::search::PointGrid& got, float edge) {
    ref.build(pts.data(), pts.size(), edge, mask.data());
    CHECK(got.cell_size() == ref.cell_size());
    CHECK(got.inv_cell_size() == ref.inv_cell_size());
    REQUIRE(got.num_cells() == ref.num_cells());
    CHECK(got.num_points() == ref.num_points());
    for (std::size_t c = 0; c < ref.num_cells(); ++c) {
      REQUIRE(got.cell_key(c) == ref.cell_key(c));  // same numbering
      REQUIRE(std::equal(got.cell_begin(c), got.cell_end(c), ref.cell_begin(c), ref.cell_end(c)));
      CHECK(got.find_cell(ref.cell_key(c)) == static_cast<std::int32_t>(c));
    }
    for (std::size_t i = 0; i < pts.size(); ++i) REQUIRE(got.cell_of(i) == ref.cell_of(i));
  };
  same(parent, 2.0f * cell);
  same(grandparent, 4.0f * cell);
  CHECK(grandparent.num_cells() < parent.num_cells());
}
