// RangeImage: the direction cells of a scan and their nearest return; the fast atan2 against
// the standard one and its four-lane form against the one-lane one; batched cells.
#include <doctest/doctest.h>
#include <dlivo/map/range_image.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

using dlivo::map::RangeImage;

TEST_CASE("fast_atan2 stays within 1e-4 rad of std::atan2 in every quadrant") {
  double worst = 0.0;
  for (int i = 0; i < 3600; ++i) {
    const double a = -3.14159265358979 + 2.0 * 3.14159265358979 * i / 3600.0;
    for (const double r : {1e-3, 1.0, 250.0}) {
      const auto y = static_cast<float>(r * std::sin(a)), x = static_cast<float>(r * std::cos(a));
      worst = std::max(
          worst, std::abs(double(dlivo::map::detail::fast_atan2(y, x)) - double(std::atan2(y, x))));
    }
  }
  CHECK(worst < 1e-4);
  CHECK(dlivo::map::detail::fast_atan2(0.0f, 0.0f) == 0.0f);
  CHECK(dlivo::map::detail::fast_atan2(1.0f, 0.0f) == doctest::Approx(1.5707963).epsilon(1e-6));
  CHECK(dlivo::map::detail::fast_atan2(0.0f, -1.0f) == doctest::Approx(3.1415926).epsilon(1e-6));
}

TEST_CASE("each cell keeps its nearest return; empty cells and other directions give none") {
  RangeImage image({0.5, 1.0});
  const Eigen::Vector3f origin(1.0f, 2.0f, 0.5f);
  // A wall 5 m ahead along +x and a nearer object in front of part of it.
  std::vector<Eigen::Vector3f> returns;
  for (int j = -50; j <= 50; ++j)
    for (int k = -25; k <= 25; ++k)
      returns.push_back(origin + Eigen::Vector3f(5.0f, 0.02f * j, 0.02f * k));
  returns.push_back(origin + Eigen::Vector3f(2.0f, 0.0f, 0.0f));
  image.build(origin, returns.data(), returns.size());
  float range = 0.0f;
  Eigen::Vector3f where = Eigen::Vector3f::Zero();
  // Straight ahead the object (2 m) is the nearest return.
  CHECK(image.nearest_return(origin + Eigen::Vector3f(3.0f, 0.0f, 0.0f), range, &where) ==
        doctest::Approx(2.0f));
  CHECK(range == doctest::Approx(3.0f));
  CHECK((where - returns.back()).norm() < 1e-6f);
  // Off to the side only the wall: the cell's nearest return is about 5 m away.
  const Eigen::Vector3f side(2.5f, 0.3f, 0.2f);
  const float r_wall = image.nearest_return(origin + side, range);
  CHECK(r_wall == doctest::Approx(5.0f * side.norm() / side.x()).epsilon(0.01));
  // Behind the sensor nothing was seen.
  CHECK(image.nearest_return(origin + Eigen::Vector3f(-3.0f, 0.0f, 0.0f), range) == 0.0f);
  CHECK(image.occupied_cells() > 10);
}

TEST_CASE("a new build forgets the previous scan; invalid returns are skipped") {
  RangeImage image;
  const Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<Eigen::Vector3f> first{{4, 0, 0}, {nan, 0, 0}, {0, 0, 0}};
  image.build(origin, first.data(), first.size());
  float range = 0.0f;
  CHECK(image.nearest_return({2, 0, 0}, range) == doctest::Approx(4.0f));
  CHECK(image.occupied_cells() == 1);
  std::vector<Eigen::Vector3f> second{{0, 4, 0}};
  image.build(origin, second.data(), second.size());
  CHECK(image.nearest_return({2, 0, 0}, range) == 0.0f);
  CHECK(image.nearest_return({0, 1, 0}, range) == doctest::Approx(4.0f));
  // A point on the vertical axis and at the poles has a cell too.
  std::vector<Eigen::Vector3f> poles{{0, 0, 3}, {0, 0, -3}};
  image.build(origin, poles.data(), poles.size());
  CHECK(image.nearest_return({0, 0, 1}, range) == doctest::Approx(3.0f));
  CHECK(image.nearest_return({0, 0, -1}, range) == doctest::Approx(3.0f));
}

TEST_CASE("range image settings are checked") {
  CHECK_THROWS(RangeImage({0.0, 1.0}));
  CHECK_THROWS(RangeImage({1.0, 95.0}));
}

TEST_CASE("the four-lane atan2 agrees with the one-lane one") {
#if defined(__SSE2__)
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-5.0f, 5.0f);
  std::vector<float> ys, xs;
  for (int i = 0; i < 4000; ++i) ys.push_back(u(rng)), xs.push_back(u(rng));
  for (const float v : {0.0f, -0.0f, 1.0f, -1.0f, 1e-30f}) {  // axes, signed zeros, diagonals
    for (const float w : {0.0f, -0.0f, 2.0f, -2.0f, 1.0f, -1.0f}) ys.push_back(v), xs.push_back(w);
  }
  while (ys.size() % 4 != 0) ys.push_back(0.0f), xs.push_back(0.0f);
  double worst = 0.0;
  for (std::size_t i = 0; i < ys.size(); i += 4) {
    alignas(16) float out[4];
    _mm_store_ps(out, dlivo::map::detail::fast_atan2_4(_mm_loadu_ps(&ys[i]), _mm_loadu_ps(&xs[i])));
    for (std::size_t l = 0; l < 4; ++l)
      worst = std::max(
          worst,
          std::abs(double(out[l]) - double(dlivo::map::detail::fast_atan2(ys[i + l], xs[i + l]))));
  }
  CHECK(worst < 1e-6);  // equal without FMA contraction of the one-lane polynomial
#endif
}

TEST_CASE("batched cells are the direction cells of the points") {
  // Against std::atan2 in double, away from cell edges (where the fast atan2's 1e-4 rad may
  // cross them): a lane mix-up, a swapped row and column or a wrong clamp would show.
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-20.0f, 20.0f);
  const dlivo::map::RangeImageSettings settings{0.5, 1.5};
  RangeImage image(settings);
  const Eigen::Vector3f origin(1.0f, -2.0f, 0.5f);
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 3000; ++i) points.emplace_back(u(rng), u(rng), 0.3f * u(rng));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  points.push_back(origin);                                      // no direction
  points.emplace_back(nan, 0.0f, 0.0f);                          // not finite
  points.push_back(origin + Eigen::Vector3f(0.0f, 0.0f, 4.0f));  // the pole
  image.build(origin, points.data(), 0);                         // sets the origin
  const double pi = 3.14159265358979323846, deg = pi / 180.0;
  std::size_t compared = 0;
  for (std::size_t first = 0; first < points.size(); first += RangeImage::kBatch) {
    const std::size_t m = std::min(RangeImage::kBatch, points.size() - first);
    std::uint32_t cells[RangeImage::kBatch];
    float ranges[RangeImage::kBatch];
    image.cells_of([&](std::size_t j) -> const Eigen::Vector3f& { return points[first + j]; }, m,
                   cells, ranges);
    for (std::size_t j = 0; j < m; ++j) {
      const Eigen::Vector3d d = (points[first + j] - origin).cast<double>();
      const double range = d.norm();
      if (!(range > 1e-3)) {
        CHECK(cells[j] == RangeImage::kNoCell);
        continue;
      }
      CHECK(ranges[j] == doctest::Approx(range).epsilon(1e-6));
      const double col = (std::atan2(d.y(), d.x()) + pi) / (settings.azimuth_resolution * deg);
      const double row = (std::atan2(d.z(), std::hypot(d.x(), d.y())) + 0.5 * pi) /
                         (settings.elevation_resolution * deg);
      auto near_edge = [](double v) { return std::abs(v - std::round(v)) < 0.05; };
      if (near_edge(col) || near_edge(row)) continue;
      const auto expected = static_cast<std::uint32_t>(
          std::min(static_cast<int>(row), image.rows() - 1) * image.cols() +
          std::min(static_cast<int>(col), image.cols() - 1));
      CHECK(cells[j] == expected);
      ++compared;
    }
  }
  CHECK(compared > 2000);
}
