// The memory's growth: hops of its radius from the seeds through static points, stopped by
// structure, pending points and the step count; and on random scenes equal to a brute-force
// breadth-first search over all point pairs.
#include <doctest/doctest.h>
#include <dlivo/dynamic/memory_growth.hpp>

#include <cstdint>
#include <random>
#include <vector>

using dlivo::dynamic::Label;
using dlivo::dynamic::MemoryGrowth;

namespace {
/// What the header states, by brute force: round after round, every static point within
/// `radius` of a point turned dynamic the round before (the seeds first) and not on structure
/// turns dynamic.
template <typename OnStructure>
std::vector<Label> brute_force(const std::vector<Eigen::Vector3f>& points,
                               std::vector<Label> labels, const std::vector<std::uint32_t>& seeds,
                               float radius, int steps, OnStructure&& on_structure) {
  std::vector<std::uint32_t> frontier = seeds;
  for (int step = 0; step < steps; ++step) {
    std::vector<std::uint32_t> next;
    for (std::uint32_t j = 0; j < points.size(); ++j) {
      if (labels[j] != Label::kStatic || on_structure(points[j])) continue;
      for (const std::uint32_t q : frontier)
        if ((points[j] - points[q]).norm() <= radius) {
          next.push_back(j);
          break;
        }
    }
    for (const std::uint32_t j : next) labels[j] = Label::kDynamic;
    frontier = next;
  }
  return labels;
}
}  // namespace

TEST_CASE("the growth walks its steps along a line of points and stops at structure") {
  // Points 0.1 m apart on the x axis; the seed is point 0.
  std::vector<Eigen::Vector3f> points;
  for (int i = 0; i < 20; ++i) points.emplace_back(0.1f * i, 0.0f, 0.0f);
  dlivo::search::PointGrid grid;
  grid.build(points.data(), points.size(), 0.2f);
  const std::vector<std::uint32_t> seeds{0};
  auto fresh = [&] {
    std::vector<Label> labels(points.size(), Label::kStatic);
    labels[0] = Label::kDynamic;
    return labels;
  };
  auto count_dynamic = [](const std::vector<Label>& l) {
    int n = 0;
    for (Label x : l) n += x == Label::kDynamic;
    return n;
  };
  MemoryGrowth growth;
  const auto nowhere = [](const Eigen::Vector3f&) { return false; };

  SUBCASE("one point per hop of 0.15 m") {
    std::vector<Label> labels = fresh();
    CHECK(growth.run(points.data(), grid, labels, seeds, 0.15f, 3, nowhere) == 3);
    CHECK(count_dynamic(labels) == 4);
    CHECK(labels[3] == Label::kDynamic);
    CHECK(labels[4] == Label::kStatic);
  }
  SUBCASE("no steps: nothing grows") {
    std::vector<Label> labels = fresh();
    CHECK(growth.run(points.data(), grid, labels, seeds, 0.15f, 0, nowhere) == 0);
    CHECK(count_dynamic(labels) == 1);
  }
  SUBCASE("structure at x = 0.2 stops the walk and stays static") {
    std::vector<Label> labels = fresh();
    const auto wall = [](const Eigen::Vector3f& p) { return p.x() > 0.15f && p.x() < 0.25f; };
    CHECK(growth.run(points.data(), grid, labels, seeds, 0.15f, 5, wall) == 1);
    CHECK(labels[1] == Label::kDynamic);
    CHECK(labels[2] == Label::kStatic);
    CHECK(labels[3] == Label::kStatic);
  }
  SUBCASE("a pending point is not a static one: it blocks the walk and keeps its label") {
    std::vector<Label> labels = fresh();
    labels[2] = Label::kPending;
    CHECK(growth.run(points.data(), grid, labels, seeds, 0.15f, 5, nowhere) == 1);
    CHECK(labels[2] == Label::kPending);
    CHECK(labels[3] == Label::kStatic);
  }
}

TEST_CASE("the growth equals a brute-force breadth-first search on random scenes") {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  MemoryGrowth growth;  // reused across scenes, as the detector does
  std::size_t total_grown = 0, total_blocked = 0;
  for (int scene = 0; scene < 8; ++scene) {
    CAPTURE(scene);
    std::vector<Eigen::Vector3f> points;
    std::vector<Label> labels;
    for (int i = 0; i < 1500; ++i) {
      points.emplace_back(u(rng), u(rng), 0.5f * u(rng));
      const float r = 0.5f * (u(rng) + 1.0f);
      labels.push_back(r < 0.05f ? Label::kDynamic : r < 0.1f ? Label::kPending : Label::kStatic);
    }
    std::vector<std::uint32_t> seeds;
    for (std::uint32_t i = 0; i < points.size(); ++i)
      if (labels[i] == Label::kDynamic && seeds.size() < 12) seeds.push_back(i);
    // Structure: a slab and a ball, so the walk is blocked in places.
    const auto structure = [](const Eigen::Vector3f& p) {
      return p.z() < -0.3f || (p - Eigen::Vector3f(0.4f, -0.2f, 0.0f)).norm() < 0.3f;
    };
    const float radius = 0.12f;
    const int steps = 2 + scene % 4;
    const std::vector<Label> expected =
        brute_force(points, labels, seeds, radius, steps, structure);
    dlivo::search::PointGrid grid;
    grid.build(points.data(), points.size(), scene % 2 ? 0.1f : 0.25f);
    std::vector<Label> got = labels;
    const std::size_t grown = growth.run(points.data(), grid, got, seeds, radius, steps, structure);
    std::size_t changed = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      CHECK(got[i] == expected[i]);
      changed += got[i] != labels[i];
      // Structure the walk reached and had to leave static.
      if (got[i] != Label::kStatic || !structure(points[i])) continue;
      for (std::size_t j = 0; j < points.size(); ++j)
        if (got[j] == Label::kDynamic && (points[j] - points[i]).norm() <= radius) {
          ++total_blocked;
          break;
        }
    }
    CHECK(grown == changed);
    total_grown += grown;
  }
  // Both sides of the test occur often: points grown, and structure the walk reached.
  CHECK(total_grown > 200);
  CHECK(total_blocked > 200);
}
