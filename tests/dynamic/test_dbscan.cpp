// DBSCAN with the grid search equals a textbook brute-force DBSCAN (same canonical order),
// on random clustered data and on edge cases.
#include <doctest/doctest.h>
#include <dlivo/dynamic/dbscan.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

using dlivo::dynamic::DbscanSettings;
using dlivo::dynamic::kDbscanNoise;
using dlivo::dynamic::PointDbscan;

namespace {
/// The reference: O(n^2) neighbourhoods, seeds in index order, full expansion, FIFO frontier.
std::vector<std::int32_t> brute_force_dbscan(const std::vector<Eigen::Vector3f>& p, float eps,
                                             int min_points) {
  const std::size_t n = p.size();
  auto neighbours = [&](std::size_t i) {
    std::vector<std::size_t> out;
    for (std::size_t j = 0; j < n; ++j)
      if ((p[i] - p[j]).squaredNorm() <= eps * eps) out.push_back(j);
    return out;
  };
  std::vector<std::int32_t> label(n, -2);
  std::int32_t next = 0;
  for (std::size_t s = 0; s < n; ++s) {
    if (label[s] != -2) continue;
    auto nb = neighbours(s);
    if (static_cast<int>(nb.size()) < min_points) {
      label[s] = -1;
      continue;
    }
    const std::int32_t id = next++;
    label[s] = id;
    std::vector<std::size_t> frontier;
    for (std::size_t j : nb) {
      if (label[j] == -2) frontier.push_back(j);
      if (label[j] < 0) label[j] = id;
    }
    for (std::size_t f = 0; f < frontier.size(); ++f) {
      auto nb2 = neighbours(frontier[f]);
      if (static_cast<int>(nb2.size()) < min_points) continue;
      for (std::size_t j : nb2) {
        if (label[j] == -2) frontier.push_back(j);
        if (label[j] < 0) label[j] = id;
      }
    }
  }
  return label;
}

std::vector<Eigen::Vector3f> clustered(std::mt19937& rng, int blobs, int per_blob, int noise) {
  std::uniform_real_distribution<float> u(-5.0f, 5.0f);
  std::normal_distribution<float> g(0.0f, 0.15f);
  std::vector<Eigen::Vector3f> p;
  for (int b = 0; b < blobs; ++b) {
    const Eigen::Vector3f c(u(rng), u(rng), 0.3f * u(rng));
    for (int i = 0; i < per_blob; ++i) p.push_back(c + Eigen::Vector3f(g(rng), g(rng), g(rng)));
  }
  for (int i = 0; i < noise; ++i) p.emplace_back(u(rng), u(rng), u(rng));
  std::shuffle(p.begin(), p.end(), rng);
  return p;
}
}  // namespace

TEST_CASE("grid DBSCAN equals brute-force DBSCAN on random clustered data") {
  std::mt19937 rng(17);
  PointDbscan dbscan;
  std::vector<std::int32_t> labels;
  for (int trial = 0; trial < 12; ++trial) {
    const auto p = clustered(rng, 3 + trial % 5, 40 + 10 * trial, 60);
    for (const float eps : {0.1f, 0.25f, 0.6f}) {
      for (const int min_points : {1, 4, 10}) {
        DbscanSettings s;
        s.eps = eps;
        s.min_points = min_points;
        const std::int32_t clusters = dbscan.run(p.data(), p.size(), s, labels);
        const auto ref = brute_force_dbscan(p, eps, min_points);
        REQUIRE(labels == ref);
        CHECK(clusters == *std::max_element(ref.begin(), ref.end()) + 1);
      }
    }
  }
}

TEST_CASE("grid DBSCAN equals brute force on dense blobs, lattices at exactly eps, far from 0") {
  std::mt19937 rng(5);
  PointDbscan dbscan;
  std::vector<std::int32_t> labels;
  auto check = [&](const std::vector<Eigen::Vector3f>& p, float eps, int min_points) {
    DbscanSettings s;
    s.eps = eps;
    s.min_points = min_points;
    dbscan.run(p.data(), p.size(), s, labels);
    REQUIRE(labels == brute_force_dbscan(p, eps, min_points));
  };
  // Dense blobs: most cells hold enough points to be all core without a search, and the
  // sparse fringe has border points between two blobs.
  std::normal_distribution<float> g(0.0f, 0.06f);
  std::uniform_real_distribution<float> u(-0.6f, 0.6f);
  for (int trial = 0; trial < 4; ++trial) {
    std::vector<Eigen::Vector3f> p;
    const Eigen::Vector3f offset =
        trial < 2 ? Eigen::Vector3f::Zero() : Eigen::Vector3f(812.3f, -455.1f, 20.7f);
    for (const float cx : {0.0f, 0.45f})
      for (int i = 0; i < 900; ++i)
        p.push_back(offset + Eigen::Vector3f(cx + g(rng), g(rng), g(rng)));
    for (int i = 0; i < 200; ++i) p.push_back(offset + Eigen::Vector3f(u(rng), u(rng), u(rng)));
    std::shuffle(p.begin(), p.end(), rng);
    for (const int min_points : {2, 5, 30, 120}) check(p, 0.2f, min_points);
    check(p, 0.05f, 4);
  }
  // Lattices with spacing eps: every neighbour lies at exactly eps (a float tie that both
  // sides must decide alike); a missing lattice site splits the line.
  for (const float eps : {0.25f, 0.2f, 0.1f}) {
    std::vector<Eigen::Vector3f> p;
    for (int z = 0; z < 3; ++z)
      for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 6; ++x)
          if (!(x == 3 && y == 0))
            p.emplace_back(eps * static_cast<float>(x), eps * static_cast<float>(y),
                           eps * static_cast<float>(z));
    for (int x = 0; x < 9; ++x) p.emplace_back(eps * static_cast<float>(x), -3.0f, 0.0f);
    p.emplace_back(eps * 4.0f, -3.0f, 0.0f);  // a duplicate
    for (const int min_points : {1, 2, 3, 4, 7}) check(p, eps, min_points);
  }
}

TEST_CASE("grid DBSCAN: pairs exactly eps apart across cell borders, far from the origin") {
  // Each pair's first point sits just below a cell border of the grid (edges of
  // PointDbscan::kCellEdge eps), its partner eps away along an axis or a diagonal: the pair
  // spans the most cells a neighbour can. With min_points 2 every pair is one cluster.
  const float eps = 0.2f;
  const float edge = PointDbscan::kCellEdge * eps;
  PointDbscan dbscan;
  std::vector<std::int32_t> labels;
  for (const float cells : {10.0f, 5.0e4f, 1.0e5f}) {
    std::vector<Eigen::Vector3f> p;
    const Eigen::Vector3f dirs[] = {{1, 0, 0},
                                    {0, -1, 0},
                                    {0, 0, 1},
                                    Eigen::Vector3f(1, 1, 0).normalized(),
                                    Eigen::Vector3f(-1, 1, 1).normalized()};
    for (int k = 0; k < 5; ++k) {
      const float border = (cells + static_cast<float>(40 * k)) * edge;
      const float below = std::nextafter(border, 0.0f);
      const Eigen::Vector3f a(below, -below, below);
      Eigen::Vector3f b = a + eps * dirs[k];
      // Far out the sum rounds, maybe beyond eps: step b towards a, one float at a time.
      for (int step = 0; step < 1000 && (b - a).squaredNorm() > eps * eps; ++step)
        for (int c = 0; c < 3; ++c) b[c] = std::nextafter(b[c], a[c]);
      REQUIRE((b - a).squaredNorm() <= eps * eps);
      REQUIRE((b - a).squaredNorm() > 0.95f * eps * eps);
      p.push_back(a);
      p.push_back(b);
    }
    DbscanSettings s;
    s.eps = eps;
    s.min_points = 2;
    CHECK(dbscan.run(p.data(), p.size(), s, labels) == 5);
    CHECK(labels == brute_force_dbscan(p, eps, 2));
  }
}

TEST_CASE("grid DBSCAN: a border point between two clusters joins the one found first") {
  // eps 0.1, min_points 4, along x: the border point B (0.001) reaches one core of each
  // cluster: a0 (-0.094) of A in another cell, c0 (0.051) of C in its own cell; A and C stay
  // apart (0.145). B takes the cluster whose lowest point comes first, whichever cell.
  const std::vector<float> a = {-0.094f, -0.119f, -0.139f, -0.159f};
  const std::vector<float> c = {0.051f, 0.111f, 0.121f, 0.131f};
  PointDbscan dbscan;
  std::vector<std::int32_t> labels;
  DbscanSettings s;
  s.eps = 0.1;
  s.min_points = 4;
  for (const bool a_first : {true, false}) {
    std::vector<Eigen::Vector3f> p;
    for (const float x : a_first ? a : c) p.emplace_back(x, 0.05f, 0.05f);
    for (const float x : a_first ? c : a) p.emplace_back(x, 0.05f, 0.05f);
    p.emplace_back(0.001f, 0.05f, 0.05f);
    CHECK(dbscan.run(p.data(), p.size(), s, labels) == 2);
    REQUIRE(labels == brute_force_dbscan(p, 0.1f, 4));
    CHECK(labels.back() == 0);
    CHECK(labels[a_first ? 0 : 4] == (a_first ? 0 : 1));  // A's cluster
  }
}

TEST_CASE("grid DBSCAN: points with a non-finite coordinate are noise") {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<Eigen::Vector3f> p;
  for (int i = 0; i < 4; ++i) p.emplace_back(0.0f, nan, 0.0f);
  for (int i = 0; i < 4; ++i) p.emplace_back(inf, 0.0f, 0.0f);
  for (int i = 0; i < 4; ++i) p.emplace_back(0.01f * static_cast<float>(i), 0.0f, 0.0f);
  PointDbscan dbscan;
  std::vector<std::int32_t> labels;
  DbscanSettings s;
  s.eps = 0.1;
  s.min_points = 1;
  CHECK(dbscan.run(p.data(), p.size(), s, labels) == 1);  // the four finite points
  CHECK(std::count(labels.begin(), labels.begin() + 8, kDbscanNoise) == 8);
  CHECK(labels == brute_force_dbscan(p, 0.1f, 1));
}

TEST_CASE("dbscan() over a brute-force neighbour search equals the reference") {
  std::mt19937 rng(3);
  const auto p = clustered(rng, 4, 60, 40);
  dlivo::dynamic::DbscanScratch scratch;
  std::vector<std::int32_t> labels;
  for (const float eps : {0.1f, 0.3f}) {
    auto brute_search = [&](std::uint32_t i, auto&& f) {
      for (std::uint32_t j = 0; j < p.size(); ++j)
        if ((p[i] - p[j]).squaredNorm() <= eps * eps) f(j);
    };
    dlivo::dynamic::dbscan(p.size(), brute_search, 4, labels, scratch);
    CHECK(labels == brute_force_dbscan(p, eps, 4));
  }
}

TEST_CASE("DBSCAN edge cases: empty input, all noise, one cluster") {
  PointDbscan dbscan;
  std::vector<std::int32_t> labels;
  DbscanSettings s;
  CHECK(dbscan.run(nullptr, 0, s, labels) == 0);
  CHECK(labels.empty());
  const std::vector<Eigen::Vector3f> far{{0, 0, 0}, {5, 0, 0}, {0, 5, 0}};
  CHECK(dbscan.run(far.data(), far.size(), s, labels) == 0);
  CHECK(std::count(labels.begin(), labels.end(), kDbscanNoise) == 3);
  std::vector<Eigen::Vector3f> line;
  for (int i = 0; i < 50; ++i) line.emplace_back(0.05f * static_cast<float>(i), 0, 0);
  CHECK(dbscan.run(line.data(), line.size(), s, labels) == 1);
  CHECK(std::count(labels.begin(), labels.end(), 0) == 50);
  s.eps = 0.0;
  CHECK_THROWS_AS(dbscan.run(line.data(), line.size(), s, labels), dlivo::Error);
}
