// The ground rule: the lowest, two-way flat surface of its column, well below the sensor, is
// ground; a point with returns under it, a scan line across a vertical face, a surface close
// below the sensor and a disabled rule are not. In the detector it turns a sparse far floor
// spot, which the delayed queue would discard, static: at its first retry once the window
// holds half a second, at its last retry before.
#include <doctest/doctest.h>
#include <dlivo/dynamic/detector.hpp>
#include <dlivo/dynamic/ground_rule.hpp>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "sweep_window.hpp"

using dlivo::dynamic::DetectorSettings;
using dlivo::dynamic::DynamicDetector;
using dlivo::dynamic::Fate;
using dlivo::dynamic::GroundRuleSettings;
using dlivo::dynamic::Label;
using dlivo::dynamic::on_ground;
using dlivo::dynamic::ShortTermMap;

namespace {
const Eigen::Vector3f kSensor(0.0f, 0.0f, 1.8f);  // a car-mounted sensor, road at z = 0

template <typename At>
ShortTermMap window_of(At&& at) {
  return dlivo_test::sweep_window(at, kSensor.cast<double>());
}

/// Sparse returns on the road around (x, y): `per_sweep` random spots within 1 m per sweep.
std::vector<Eigen::Vector3f> road_returns(float x, float y, int per_sweep, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < per_sweep; ++i) pts.emplace_back(x + u(rng), y + u(rng), noise(rng));
  return pts;
}
}  // namespace

TEST_CASE("the ground rule: the lowest flat surface of its column, well below the sensor") {
  std::mt19937 rng(7);
  const Eigen::Vector3f spot(20.0f, 0.0f, 0.0f);
  GroundRuleSettings s;

  SUBCASE("sparse road: one return per sweep within a metre is enough") {
    const ShortTermMap map = window_of([&](int) { return road_returns(20.0f, 0.0f, 1, rng); });
    CHECK(on_ground(map, spot, kSensor, s));
    GroundRuleSettings off = s;
    off.enabled = false;
    CHECK_FALSE(on_ground(map, spot, kSensor, off));
    GroundRuleSettings more = s;
    more.min_support = 20;  // only 10 returns in the column
    CHECK_FALSE(on_ground(map, spot, kSensor, more));
  }
  SUBCASE("a point with returns under it stands on something") {
    // A pedestrian's hip at 0.9 m over the road: its column holds the road below it.
    const ShortTermMap map = window_of([&](int) {
      std::vector<Eigen::Vector3f> pts = road_returns(20.0f, 0.0f, 2, rng);
      for (const float dy : {-0.5f, 0.0f, 0.5f}) pts.emplace_back(20.0f, dy, 0.9f);
      return pts;
    });
    CHECK_FALSE(on_ground(map, Eigen::Vector3f(20.0f, 0.0f, 0.9f), kSensor, s));
    CHECK(on_ground(map, spot, kSensor, s));  // the road itself still is ground
  }
  SUBCASE("a lower surface out to the wider radius, below the grade cone") {
    // The spot's own metre is flat, a return 2 m away lies 0.4 m lower, below the cone
    // (0.1 m band + 0.1 m/m grade x 2 m = 0.3 m): the spot is a raised surface.
    const ShortTermMap map = window_of([&](int k) {
      std::vector<Eigen::Vector3f> pts = road_returns(20.0f, 0.0f, 1, rng);
      if (k == 4) pts.emplace_back(22.0f, 0.0f, -0.4f);
      return pts;
    });
    CHECK_FALSE(on_ground(map, spot, kSensor, s));
    GroundRuleSettings narrow = s;
    narrow.below_radius = 1.0;  // the lower return is outside the column now
    CHECK(on_ground(map, spot, kSensor, narrow));
  }
  SUBCASE("a road on a 5 % slope is ground") {
    const ShortTermMap map = window_of([&](int) {
      std::vector<Eigen::Vector3f> pts = road_returns(20.0f, 0.0f, 2, rng);
      for (Eigen::Vector3f& p : pts) p.z() += 0.05f * (p.x() - 20.0f);
      // and the slope goes on, lower, 2 m downhill
      pts.emplace_back(18.0f, 0.0f, -0.1f);
      return pts;
    });
    CHECK(on_ground(map, spot, kSensor, s));
  }
  SUBCASE("one scan line across a vertical face is no ground, however long") {
    // A line of returns along y at the point's height (a car's side, a wall's foot).
    const ShortTermMap map = window_of([&](int k) {
      std::vector<Eigen::Vector3f> pts;
      for (int i = -8; i <= 8; ++i)
        pts.emplace_back(20.0f + 0.002f * static_cast<float>(k), 0.1f * static_cast<float>(i),
                         0.0f);
      return pts;
    });
    CHECK_FALSE(on_ground(map, spot, kSensor, s));
  }
  SUBCASE("a flat top close below the sensor is no ground") {
    // A car's hood, 0.8 m below a car-mounted sensor, with nothing visible under it.
    const ShortTermMap map = window_of([&](int) {
      std::vector<Eigen::Vector3f> pts = road_returns(20.0f, 0.0f, 2, rng);
      for (Eigen::Vector3f& p : pts) p.z() = 1.0f;
      return pts;
    });
    CHECK_FALSE(on_ground(map, Eigen::Vector3f(20.0f, 0.0f, 1.0f), kSensor, s));
    GroundRuleSettings low = s;
    low.min_below_sensor = 0.5;
    CHECK(on_ground(map, Eigen::Vector3f(20.0f, 0.0f, 1.0f), kSensor, low));
  }
  SUBCASE("settings are validated") {
    GroundRuleSettings bad = s;
    bad.radius = 0.0;
    CHECK_THROWS(dlivo::dynamic::validate(bad));
    DetectorSettings d;
    d.ground.band = -0.1;
    CHECK_THROWS(DynamicDetector<>{d});
  }
}

namespace {
/// The rule read off its definition, over every window point: the reference that on_ground's
/// two box searches must agree with.
bool on_ground_brute_force(const std::vector<Eigen::Vector3f>& window, const Eigen::Vector3f& q,
                           const Eigen::Vector3f& origin, const GroundRuleSettings& s) {
  if (!s.enabled || q.z() > origin.z() - static_cast<float>(s.min_below_sensor)) return false;
  const double floor = q.z() - s.band, bottom = floor - s.depth;
  const double wide = std::max(s.radius, s.below_radius);
  std::vector<Eigen::Vector2d> surface;
  for (const Eigen::Vector3f& p : window) {
    const Eigen::Vector2d d(p.x() - q.x(), p.y() - q.y());
    const double h = d.norm(), z = p.z();
    if (h <= wide && z >= bottom && z < floor - s.max_grade * h) return false;  // under it
    if (h <= s.radius && z >= floor && z <= q.z() + s.band) surface.push_back(d);
  }
  if (static_cast<int>(surface.size()) < s.min_support) return false;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const auto& d : surface) mean += d;
  mean /= static_cast<double>(surface.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& d : surface) cov += (d - mean) * (d - mean).transpose();
  cov /= static_cast<double>(surface.size());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  return eig.eigenvalues()[0] >= s.min_spread * s.min_spread;
}
}  // namespace

TEST_CASE("on_ground equals the brute-force rule on random streets") {
  // A road with kerbs, parked boxes (cars, benches) and scattered clutter, queried on the
  // road, on tops and in the air; points and queries off the voxel and metre grids.
  std::mt19937 rng(2024);
  std::uniform_real_distribution<float> u(-8.0f, 8.0f), unit(0.0f, 1.0f);
  GroundRuleSettings s;
  int ground = 0, not_ground = 0;
  for (int scene = 0; scene < 6; ++scene) {
    std::vector<Eigen::Vector3f> window;
    std::vector<std::vector<Eigen::Vector3f>> sweeps(10);
    struct Box {
      Eigen::Vector3f lo, hi;
    };
    std::vector<Box> boxes;
    for (int b = 0; b < 6; ++b) {
      const Eigen::Vector3f c(u(rng), u(rng), 0.0f);
      const Eigen::Vector3f half(0.3f + 1.5f * unit(rng), 0.3f + 1.0f * unit(rng), 0.0f);
      boxes.push_back({c - half, c + half + Eigen::Vector3f(0, 0, 0.3f + 1.5f * unit(rng))});
    }
    for (int k = 0; k < 10; ++k) {
      for (int i = 0; i < 400; ++i) {
        const float x = u(rng), y = u(rng);
        float z = 0.02f * (unit(rng) - 0.5f) + (y > 6.0f ? 0.15f : 0.0f);  // kerb
        for (const Box& b : boxes)
          if (x > b.lo.x() && x < b.hi.x() && y > b.lo.y() && y < b.hi.y()) z = b.hi.z();
        sweeps[static_cast<std::size_t>(k)].emplace_back(x, y, z);
      }
      for (int i = 0; i < 20; ++i)
        sweeps[static_cast<std::size_t>(k)].emplace_back(u(rng), u(rng), 1.2f * unit(rng));
    }
    for (const auto& sw : sweeps) window.insert(window.end(), sw.begin(), sw.end());
    const ShortTermMap map = window_of([&](int k) { return sweeps[static_cast<std::size_t>(k)]; });
    for (int i = 0; i < 300; ++i) {
      const Eigen::Vector3f& on = window[static_cast<std::size_t>(rng() % window.size())];
      const Eigen::Vector3f q = i % 3 == 2 ? Eigen::Vector3f(u(rng), u(rng), 0.6f * unit(rng)) : on;
      const bool fast = on_ground(map, q, kSensor, s);
      CHECK(fast == on_ground_brute_force(window, q, kSensor, s));
      (fast ? ground : not_ground) += 1;
    }
  }
  // Both answers occur often enough for the comparison to mean something.
  CHECK(ground > 200);
  CHECK(not_ground > 200);
}

namespace {
/// The fate of a lone road spot 20 m ahead of a sensor 1.8 m over the road, seen in scan
/// `spot_scan` only, and the scan during whose classify() it was decided. Every other scan
/// returns two points within a metre of the spot: never K = 20 neighbours, nor five within
/// the near threshold, so the spot stays undecided.
struct SpotFate {
  Fate fate = Fate::kDynamic;
  int decided_at = -1;
};
SpotFate fate_of_spot(const DetectorSettings& s, int spot_scan) {
  DynamicDetector<> det(s);
  std::mt19937 rng(11);
  std::vector<Label> labels;
  SpotFate out;
  for (int k = 0; k < spot_scan + 10; ++k) {
    std::vector<Eigen::Vector3f> points{Eigen::Vector3f(20.0f, 0.0f, 0.0f)};
    if (k != spot_scan) points = road_returns(20.0f, 0.0f, 2, rng);
    const std::vector<double> times(points.size(), 0.1 * (k + 1));
    dlivo::dynamic::ScanView view;
    view.scan_id = static_cast<std::uint64_t>(k);
    view.points = points.data();
    view.times = times.data();
    view.size = points.size();
    view.origin = kSensor.cast<double>();
    view.end_time = times[0];
    det.classify(view, labels);
    if (k == spot_scan) CHECK(labels == std::vector<Label>{Label::kPending});
    for (const auto& r : det.released())
      if (r.scan_id == static_cast<std::uint64_t>(spot_scan)) out = {r.fate, k};
  }
  return out;
}
}  // namespace

TEST_CASE("the detector keeps a sparse road spot at its last retry instead of discarding it") {
  // Seen in the first scan, judged at its last retry only (scan 6: max_retries = 6).
  DetectorSettings s;
  REQUIRE(s.queue.max_retries == 6);
  s.ground.every_retry_after = -1.0;
  const SpotFate with_rule = fate_of_spot(s, 0);
  CHECK(with_rule.fate == Fate::kStatic);
  CHECK(with_rule.decided_at == 6);
  s.ground.enabled = false;
  const SpotFate without = fate_of_spot(s, 0);
  CHECK(without.fate == Fate::kDiscarded);
  CHECK(without.decided_at == 6);
}

TEST_CASE("with half a second of history, the ground rule decides at the spot's first retry") {
  DetectorSettings s;
  REQUIRE(s.ground.every_retry_after == doctest::Approx(0.5));
  // Seen in scan 7: the window then spans 0.7 s, so its first retry (scan 8) decides it.
  const SpotFate early = fate_of_spot(s, 7);
  CHECK(early.fate == Fate::kStatic);
  CHECK(early.decided_at == 8);
  // Seen in scan 3: its retry in scan 4 sees 0.4 s of history (scan ends 0.1 ... 0.5 s) and
  // waits; scan 5 brings 0.5 s and decides.
  const SpotFate later = fate_of_spot(s, 3);
  CHECK(later.fate == Fate::kStatic);
  CHECK(later.decided_at == 5);
  // A negative every_retry_after: the last retry only (scan 7 + 6).
  s.ground.every_retry_after = -1.0;
  const SpotFate last = fate_of_spot(s, 7);
  CHECK(last.fate == Fate::kStatic);
  CHECK(last.decided_at == 13);
}
