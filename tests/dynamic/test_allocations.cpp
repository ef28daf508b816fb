// Steady state allocates nothing: after a warm-up that covers a walker's whole path, frames of
// classify() and correct_current() make no heap allocation. Global operator new is replaced
// in this translation unit (it applies to the whole test executable) and counts only while
// the flag below is set.
#include <doctest/doctest.h>
#include <dlivo/dynamic/detector.hpp>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <vector>

#include "scene_fixture.hpp"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
void* counted_alloc(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  if (void* p = std::malloc(n == 0 ? 1 : n)) return p;
  throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t n) {
  return counted_alloc(n);
}
void* operator new[](std::size_t n) {
  return counted_alloc(n);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}
// The aligned forms: the large tables (core/large_table_allocator.hpp) come from them.
void* operator new(std::size_t n, std::align_val_t align) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  void* p = nullptr;
  if (posix_memalign(&p, static_cast<std::size_t>(align), n == 0 ? 1 : n) == 0) return p;
  throw std::bad_alloc();
}
void operator delete(void* p, std::align_val_t) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t, std::align_val_t) noexcept {
  std::free(p);
}

TEST_CASE("classify and correct_current allocate nothing once warm") {
  dlivo_test::Scene scene;
  scene.obstacles.push_back({{2.0, 1.5, 0.0}, {3.0, 2.5, 1.0}});
  // A walker pacing back and forth between two points, 5 s each way, forever.
  dlivo_test::Mover m;
  for (int i = 0; i <= 8; ++i) {
    m.knot_t.push_back(5.0 * i);
    m.knot_xy.push_back(i % 2 == 0 ? Eigen::Vector2d(-3.0, 1.0) : Eigen::Vector2d(3.0, 1.0));
  }
  scene.movers.push_back(m);
  dlivo::dynamic::DynamicDetector<> det;
  std::vector<dlivo::dynamic::Label> labels;
  Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
  delta.translation() = Eigen::Vector3d(0.001, 0.0, 0.0);
  const int warm = 110, measured = 30;
  std::vector<dlivo_test::Scan> scans;
  for (int k = 0; k < warm + measured; ++k) scans.push_back(dlivo_test::render(scene, k, 2));
  long during = 0;
  for (int k = 0; k < warm + measured; ++k) {
    const auto view = scans[static_cast<std::size_t>(k)].view(static_cast<std::uint64_t>(k));
    g_allocations = 0;
    g_counting = k >= warm;
    det.classify(view, labels);
    det.correct_current(delta);
    g_counting = false;
    if (k >= warm) during += g_allocations.load();
  }
  MESSAGE("allocations in " << measured << " warm frames: " << during);
  CHECK(during == 0);
  // The counter works: a vector allocates.
  g_allocations = 0;
  g_counting = true;
  std::vector<int> v(10);
  g_counting = false;
  CHECK(g_allocations.load() == 1);
}

TEST_CASE("DBSCAN allocates nothing once reserved for its number of points") {
  std::vector<Eigen::Vector3f> p;
  for (int i = 0; i < 3000; ++i) {  // two dense blobs and a sparse fringe
    const float f = static_cast<float>(i);
    const float x = (i % 3 == 0 ? 0.0f : 0.5f) + 0.1f * std::sin(0.7f * f);
    p.emplace_back(x, 0.1f * std::cos(1.3f * f), (i % 7 == 0 ? 0.5f : 0.1f) * std::sin(2.1f * f));
  }
  dlivo::dynamic::PointDbscan dbscan;
  dbscan.reserve(p.size());
  std::vector<std::int32_t> labels(p.size());
  dlivo::dynamic::DbscanSettings s;
  s.eps = 0.05;
  s.min_points = 5;
  g_allocations = 0;
  g_counting = true;
  const std::int32_t clusters = dbscan.run(p.data(), p.size(), s, labels);
  for (Eigen::Vector3f& q : p) q.x() += 0.013f;  // other cells
  dbscan.run(p.data(), p.size() / 2, s, labels);
  g_counting = false;
  CHECK(clusters >= 2);
  CHECK(g_allocations.load() == 0);
}
