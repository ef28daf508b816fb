// The short-term map: the last `window` seconds of scans, updated incrementally; the newest
// scan can be corrected; epoch rebasing keeps float times; occupancy queries; counts of the
// newest points.
#include <doctest/doctest.h>
#include <dlivo/dynamic/short_term_map.hpp>

#include <Eigen/Geometry>
#include <algorithm>
#include <deque>
#include <limits>
#include <random>
#include <tuple>
#include <vector>

using dlivo::dynamic::ShortTermMap;
using dlivo::dynamic::ShortTermMapSettings;

namespace {
struct TestScan {
  std::vector<Eigen::Vector3f> p;
  std::vector<double> t;
  double end;
};
TestScan make_scan(std::mt19937& rng, double start, int n) {
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  TestScan s;
  for (int i = 0; i < n; ++i) {
    s.p.emplace_back(u(rng), u(rng), 0.5f * u(rng));
    s.t.push_back(start + 0.1 * i / n);
  }
  s.end = start + 0.1;
  return s;
}
std::vector<std::tuple<float, float, float>> contents(const ShortTermMap& m) {
  std::vector<std::tuple<float, float, float>> out;
  m.grid().for_each_point(
      [&](const dlivo::search::TimedPoint& q) { out.emplace_back(q.x, q.y, q.z); });
  std::sort(out.begin(), out.end());
  return out;
}
}  // namespace

TEST_CASE("the map keeps exactly the scans of the last window and matches a rebuilt one") {
  std::mt19937 rng(1);
  ShortTermMap map;  // 1 s window
  std::deque<TestScan> live;
  for (int k = 0; k < 35; ++k) {
    TestScan s = make_scan(rng, 0.1 * k, 500 + 37 * (k % 5));
    map.insert_scan(s.p.data(), s.t.data(), nullptr, s.p.size(), Eigen::Vector3d::Zero(), s.end);
    live.push_back(s);
    while (s.end - live.front().end >= 1.0 - 1e-9) live.pop_front();
    REQUIRE(map.num_scans() == live.size());
    REQUIRE(map.num_scans() <= 10);
    if (k % 7 == 0) {
      std::vector<std::tuple<float, float, float>> ref;
      for (const TestScan& l : live)
        for (const auto& p : l.p) ref.emplace_back(p.x(), p.y(), p.z());
      std::sort(ref.begin(), ref.end());
      REQUIRE(contents(map) == ref);
    }
  }
  CHECK(map.num_scans() == 10);
  CHECK(map.history() == doctest::Approx(0.9));
}

TEST_CASE("masked points never enter the map") {
  std::mt19937 rng(2);
  TestScan s = make_scan(rng, 0.0, 100);
  std::vector<std::uint8_t> mask(100, 1);
  for (int i = 0; i < 100; i += 3) mask[static_cast<std::size_t>(i)] = 0;
  ShortTermMap map;
  map.insert_scan(s.p.data(), s.t.data(), mask.data(), 100, Eigen::Vector3d::Zero(), s.end);
  CHECK(map.num_points() == 66);
}

TEST_CASE("correcting the newest scan moves it and only it") {
  std::mt19937 rng(3);
  ShortTermMap map;
  TestScan a = make_scan(rng, 0.0, 300), b = make_scan(rng, 0.1, 300);
  map.insert_scan(a.p.data(), a.t.data(), nullptr, 300, Eigen::Vector3d::Zero(), a.end);
  map.insert_scan(b.p.data(), b.t.data(), nullptr, 300, Eigen::Vector3d(1, 0, 0), b.end);
  Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
  delta.linear() = Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  delta.translation() = Eigen::Vector3d(0.05, -0.03, 0.01);
  map.correct_newest(delta);
  std::vector<std::tuple<float, float, float>> ref;
  for (const auto& p : a.p) ref.emplace_back(p.x(), p.y(), p.z());
  for (const auto& p : b.p) {
    const Eigen::Vector3f q = delta.linear().cast<float>() * p + delta.translation().cast<float>();
    ref.emplace_back(q.x(), q.y(), q.z());
  }
  std::sort(ref.begin(), ref.end());
  CHECK(contents(map) == ref);
  CHECK(map.num_points() == 600);
}

TEST_CASE("occupancy: a place is occupied before t only by points taken at or before t") {
  ShortTermMap map;
  const std::vector<Eigen::Vector3f> p0{{1.0f, 0.0f, 0.0f}}, p1{{3.0f, 0.0f, 0.0f}};
  const std::vector<double> t0{0.05}, t1{0.15};
  map.insert_scan(p0.data(), t0.data(), nullptr, 1, Eigen::Vector3d::Zero(), 0.1);
  map.insert_scan(p1.data(), t1.data(), nullptr, 1, Eigen::Vector3d::Zero(), 0.2);
  const float l0 = map.local_time(0.05), l1 = map.local_time(0.15);
  CHECK(map.occupied_before({1.03f, 0.0f, 0.0f}, 0.05f, l0));
  CHECK_FALSE(map.occupied_before({1.03f, 0.0f, 0.0f}, 0.02f, l0));  // too far
  CHECK_FALSE(map.occupied_before({3.0f, 0.0f, 0.0f}, 0.05f, l0));   // too late
  CHECK(map.occupied_before({3.0f, 0.0f, 0.0f}, 0.05f, l1));
  CHECK(map.occupied_before(Eigen::Vector3f(0.9f, -0.1f, -0.1f), Eigen::Vector3f(1.1f, 0.1f, 0.1f),
                            l0));
  CHECK_FALSE(map.occupied_before(Eigen::Vector3f(2.9f, -0.1f, -0.1f),
                                  Eigen::Vector3f(3.1f, 0.1f, 0.1f), l0));
}

TEST_CASE("the epoch moves forward on long runs without disturbing relative times") {
  ShortTermMap map;
  std::vector<Eigen::Vector3f> p{{1, 1, 1}};
  double moved = 0.0;
  for (int k = 0; k < 3000; ++k) {  // 300 s at 10 Hz
    const std::vector<double> t{0.1 * k + 0.05};
    map.insert_scan(p.data(), t.data(), nullptr, 1, Eigen::Vector3d::Zero(), 0.1 * k + 0.1);
    moved += map.last_shift();
  }
  CHECK(moved > 0.0);
  CHECK(map.epoch() == doctest::Approx(0.1 + moved));  // the first scan end, moved forward
  // The newest point's local time still resolves its absolute time to a microsecond.
  float newest = -1e9f;
  map.grid().for_each_point(
      [&](const dlivo::search::TimedPoint& q) { newest = std::max(newest, q.t); });
  CHECK(static_cast<double>(newest) + map.epoch() == doctest::Approx(299.95).epsilon(1e-8));
}

TEST_CASE("a fixed sensor is recognised, a moving one is not") {
  ShortTermMap map;
  std::vector<Eigen::Vector3f> p{{1, 1, 1}};
  const std::vector<double> t{0.05};
  for (int k = 0; k < 5; ++k) {
    const std::vector<double> tk{0.1 * k + 0.05};
    map.insert_scan(p.data(), tk.data(), nullptr, 1, Eigen::Vector3d(0.001 * k, 0, 0),
                    0.1 * k + 0.1);
  }
  CHECK(map.sensor_static(0.02));
  const std::vector<double> t5{0.55};
  map.insert_scan(p.data(), t5.data(), nullptr, 1, Eigen::Vector3d(0.5, 0, 0), 0.6);
  CHECK_FALSE(map.sensor_static(0.02));
  CHECK_THROWS_AS(map.insert_scan(p.data(), t.data(), nullptr, 1, Eigen::Vector3d::Zero(), 0.6),
                  dlivo::Error);
}

TEST_CASE("the points taken since a scan ended are counted as a brute force counts them") {
  // Scans through the window, each corrected after insertion, queried for the points of the
  // scans that ended at or after an earlier end time: exactly what a scan of all points finds
  // (times of consecutive scans overlap a little, as column times may).
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  ShortTermMapSettings settings;
  settings.voxel_size = 0.3;
  ShortTermMap map(settings);
  std::deque<TestScan> live;
  std::size_t checked = 0, nonzero = 0;
  for (int k = 0; k < 25; ++k) {
    TestScan s = make_scan(rng, 0.1 * k, 400);
    for (double& t : s.t) t += 0.02 * static_cast<double>(u(rng));  // +-0.04 s, unordered
    map.insert_scan(s.p.data(), s.t.data(), nullptr, s.p.size(), Eigen::Vector3d::Zero(), s.end);
    Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
    delta.translation() = Eigen::Vector3d(0.01 * u(rng), 0.01 * u(rng), 0.0);
    map.correct_newest(delta);
    for (auto& p : s.p)  // in float, as the map moves its points
      p = delta.linear().cast<float>() * p + delta.translation().cast<float>();
    live.push_back(s);
    while (s.end - live.front().end >= 1.0 - 1e-9) live.pop_front();
    for (int j = 0; j < 40; ++j) {
      const Eigen::Vector3f q(u(rng), u(rng), 0.5f * u(rng));
      const float radius = 0.05f + 0.2f * (u(rng) + 2.0f);
      const std::size_t from = static_cast<std::size_t>(rng() % live.size());
      const double since = live[from].end;
      std::size_t expected = 0;
      for (std::size_t l = from; l < live.size(); ++l)
        for (const auto& p : live[l].p) expected += (p - q).squaredNorm() <= radius * radius;
      // Older scans' points taken after the cut count too: the bound may only be larger.
      const float cut = map.first_time_since(since);
      std::size_t older = 0;
      for (std::size_t l = 0; l < from; ++l)
        for (std::size_t i = 0; i < live[l].p.size(); ++i)
          older += map.local_time(live[l].t[i]) >= cut &&
                   (live[l].p[i] - q).squaredNorm() <= radius * radius;
      const std::size_t got = map.count_taken_since(q, radius, cut, 100000);
      CHECK(got >= expected);
      CHECK(got <= expected + older);
      nonzero += expected > 0;
      if (expected > 2) CHECK(map.count_taken_since(q, radius, cut, 2) == 2);  // stops at limit
      ++checked;
    }
  }
  CHECK(nonzero > checked / 4);
  CHECK(map.first_time_since(1e9) == std::numeric_limits<float>::infinity());
}

TEST_CASE("a block's box mask holds exactly the bits of its voxels inside the box") {
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> u(-9, 9);
  for (int trial = 0; trial < 500; ++trial) {
    const dlivo::VoxelKey first{4 * (u(rng) / 4), 4 * (u(rng) / 4), 4 * (u(rng) / 4)};
    dlivo::VoxelKey lo{u(rng), u(rng), u(rng)}, hi{u(rng), u(rng), u(rng)};
    if (lo.x > hi.x) std::swap(lo.x, hi.x);
    if (lo.y > hi.y) std::swap(lo.y, hi.y);
    if (lo.z > hi.z) std::swap(lo.z, hi.z);
    std::uint64_t expected = 0;
    for (int z = 0; z < 4; ++z)
      for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 4; ++x) {
          const dlivo::VoxelKey k{first.x + x, first.y + y, first.z + z};
          if (k.x >= lo.x && k.x <= hi.x && k.y >= lo.y && k.y <= hi.y && k.z >= lo.z &&
              k.z <= hi.z)
            expected |= dlivo::search::TimedVoxelGrid::bit_in_block(k);
        }
    REQUIRE(dlivo::dynamic::detail::block_box_mask(first, lo, hi) == expected);
  }
}

TEST_CASE("occupancy within a radius agrees with a brute force over all points") {
  // Sparse voxels (a few points each), and dense ones whose rings have wrapped after the
  // window expired its first scans (the walk then covers two runs, four points at a time).
  struct Case {
    int points_per_scan, scans;
  };
  for (const Case c : {Case{150, 6}, Case{4000, 14}}) {
    CAPTURE(c.points_per_scan);
    std::mt19937 rng(13);
    std::uniform_real_distribution<float> u(-2.0f, 2.0f);
    ShortTermMap map;
    for (int k = 0; k < c.scans; ++k) {
      TestScan s = make_scan(rng, 0.1 * k, c.points_per_scan);
      map.insert_scan(s.p.data(), s.t.data(), nullptr, s.p.size(), Eigen::Vector3d::Zero(), s.end);
    }
    std::vector<dlivo::search::TimedPoint> stored;
    map.grid().for_each_point([&](const dlivo::search::TimedPoint& q) { stored.push_back(q); });
    const double first = 0.1 * std::max(0, c.scans - 10);  // the window keeps ten scans
    int occupied = 0;
    for (int j = 0; j < 2000; ++j) {
      const Eigen::Vector3f q(u(rng), u(rng), 0.5f * u(rng));
      const float radius = c.points_per_scan > 1000 ? 0.01f + 0.02f * (u(rng) + 2.0f)
                                                    : 0.02f + 0.1f * (u(rng) + 2.0f);
      const double before = first + 0.05 + 0.1 * (u(rng) + 2.0f);
      const float t = map.local_time(before);
      bool expected = false;
      for (const dlivo::search::TimedPoint& p : stored) {
        const float dx = p.x - q.x(), dy = p.y - q.y(), dz = p.z - q.z();
        expected = expected || (p.t <= t && dx * dx + dy * dy + dz * dz <= radius * radius);
      }
      REQUIRE(map.occupied_before(q, radius, t) == expected);
      occupied += expected;
    }
    CHECK(occupied > 200);
    CHECK(occupied < 1800);
  }
}
