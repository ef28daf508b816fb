// The walk both growths share: a point is offered while it is open and unclaimed, exactly the
// open unclaimed points within the radius are offered (brute force over all points), a
// declined point is offered again later and a claimed one never.
#include <doctest/doctest.h>
#include <dlivo/dynamic/detail/region_growth.hpp>

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

using dlivo::dynamic::detail::RegionGrowth;

TEST_CASE("the region growth offers what a brute-force scan of the open points would") {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> coord(0.0f, 2.0f);
  for (int scene = 0; scene < 6; ++scene) {
    CAPTURE(scene);
    std::vector<Eigen::Vector3f> points(800);
    for (auto& p : points) p = {coord(rng), coord(rng), 0.5f * coord(rng)};
    dlivo::search::PointGrid grid;
    grid.build(points.data(), points.size(), 0.15f);
    std::vector<std::uint8_t> open(points.size());
    for (auto& o : open) o = (rng() % 4) != 0;  // a quarter never open
    std::vector<std::uint8_t> claimed(points.size(), 0);
    RegionGrowth region;
    region.begin(grid, [&](std::size_t i) { return open[i] != 0; });

    std::size_t offered_total = 0, declined_total = 0;
    for (int query = 0; query < 150; ++query) {
      const Eigen::Vector3f q(coord(rng), coord(rng), 0.5f * coord(rng));
      const float radius = 0.05f + 0.3f * coord(rng) / 2.0f;
      std::vector<std::uint32_t> expected;
      for (std::uint32_t j = 0; j < points.size(); ++j)
        if (open[j] && !claimed[j] && (points[j] - q).squaredNorm() <= radius * radius)
          expected.push_back(j);
      std::vector<std::uint32_t> offered;
      region.visit_near(grid, q, radius, [&](std::uint32_t j) {
        offered.push_back(j);
        const bool claim = (j + static_cast<std::uint32_t>(query)) % 3 != 0;  // decline some
        if (claim) claimed[j] = 1;
        declined_total += !claim;
        return claim;
      });
      offered_total += offered.size();
      std::sort(offered.begin(), offered.end());
      CHECK(std::adjacent_find(offered.begin(), offered.end()) == offered.end());
      CHECK(offered == expected);
    }
    // The scenes exercise both answers, and points declined once are claimed later.
    CHECK(offered_total > 500);
    CHECK(declined_total > 100);
  }
}

TEST_CASE("a claimed point is never offered again, and begin() opens the points again") {
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 10; ++i) points.emplace_back(0.01f * static_cast<float>(i), 0.0f, 0.0f);
  dlivo::search::PointGrid grid;
  grid.build(points.data(), points.size(), 1.0f);  // one cell
  RegionGrowth region;
  region.begin(grid, [](std::size_t i) { return i != 3; });
  int offers = 0;
  region.visit_near(grid, points[0], 0.5f, [&](std::uint32_t j) {
    ++offers;
    CHECK(j != 3u);
    return true;
  });
  CHECK(offers == 9);
  region.visit_near(grid, points[0], 0.5f, [&](std::uint32_t) {
    ++offers;
    return true;
  });
  CHECK(offers == 9);
  // A new begin() opens the points again.
  region.begin(grid, [](std::size_t) { return true; });
  region.visit_near(grid, points[5], 0.5f, [&](std::uint32_t) {
    ++offers;
    return false;
  });
  CHECK(offers == 19);
}
