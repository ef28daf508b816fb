// The speed shortcuts of the S-T reading change no decision: stopping the neighbour search at
// the distance threshold keeps every state of the full search (with TD), and the
// coarse-to-fine reading labels a walking pedestrian and a static room like the reading of
// every query voxel; at a queued point's last retry, a sparse neighbourhood at rest reads
// stable and a sparse mover does not.
#include <doctest/doctest.h>
#include <dlivo/dynamic/detector.hpp>
#include <dlivo/dynamic/st_classifier.hpp>

#include <cstddef>
#include <random>
#include <vector>

#include "scene_fixture.hpp"
#include "sweep_window.hpp"

using dlivo::dynamic::DetectorSettings;
using dlivo::dynamic::DynamicDetector;
using dlivo::dynamic::Label;
using dlivo::dynamic::PointState;
using dlivo::dynamic::Reason;
using dlivo::dynamic::ShortTermMap;
using dlivo::dynamic::StClassifier;

namespace {
dlivo_test::Scene walking_room() {
  dlivo_test::Scene s;
  s.obstacles.push_back({{2.0, 1.5, 0.0}, {3.0, 2.5, 1.0}});
  s.movers.push_back(dlivo_test::walker({-3.0, 2.0}, {3.0, 0.5}, 1.2, 0.0));
  return s;
}
}  // namespace

TEST_CASE("stopping the search at the distance threshold keeps every state of the full search") {
  const dlivo_test::Scene scene = walking_room();
  ShortTermMap map;
  dlivo_test::Scan last;
  for (int k = 0; k < 12; ++k) {
    last = dlivo_test::render(scene, k, 2);
    map.insert_scan(last.points.data(), last.times.data(), nullptr, last.points.size(), last.origin,
                    last.end_time);
  }
  DetectorSettings full, shortcut;
  full.stop_at_threshold = false;
  shortcut.stop_at_threshold = true;
  StClassifier<float> a(full), b(shortcut);
  const Eigen::Vector3f origin = last.origin.cast<float>();
  // The newest sweep's points, and points moved off the surfaces into free space (sparse
  // neighbourhoods, where the two searches differ most).
  std::mt19937 rng(7);
  std::normal_distribution<float> off(0.0f, 0.3f);
  std::size_t compared = 0, failing = 0, too_far_full = 0;
  for (std::size_t i = 0; i < last.points.size(); i += 7) {
    for (int moved = 0; moved < 2; ++moved) {
      Eigen::Vector3f q = last.points[i];
      if (moved) q += Eigen::Vector3f(off(rng), off(rng), off(rng));
      const float t = map.local_time(last.times[i]);
      const auto ea = a.evaluate(map, q, t, origin, true);
      const auto eb = b.evaluate(map, q, t, origin, true);
      REQUIRE(ea.state == eb.state);
      if (ea.state == PointState::kUnknown) ++failing;
      too_far_full += ea.reason == Reason::kTooFar;
      // A valid neighbourhood lies inside the threshold: both searches found the same one.
      if (ea.reason == Reason::kStable || ea.reason == Reason::kUnstable) {
        CHECK(eb.reason == ea.reason);
        CHECK(eb.nt == doctest::Approx(ea.nt).epsilon(1e-6));
      }
      ++compared;
    }
  }
  MESSAGE(compared << " queries, " << failing << " unknown, " << too_far_full << " too far");
  CHECK(failing > compared / 20);  // the comparison covers failing neighbourhoods too
  CHECK(too_far_full > 0);
}

TEST_CASE("coarse-to-fine reading labels like the reading of every query voxel") {
  const dlivo_test::Scene scene = walking_room();
  DetectorSettings fine, coarse;
  fine.coarse_levels = 0;
  // coarse keeps the default levels
  DynamicDetector<> a(fine), b(coarse);
  std::vector<Label> la, lb;
  std::size_t differ = 0, points = 0, mover = 0, mover_a = 0, mover_b = 0, queries_a = 0,
              queries_b = 0;
  for (int k = 0; k < 40; ++k) {
    const auto scan = dlivo_test::render(scene, k);
    a.classify(scan.view(static_cast<std::uint64_t>(k)), la);
    b.classify(scan.view(static_cast<std::uint64_t>(k)), lb);
    if (k < 10) continue;
    queries_a += a.stats().queries;
    queries_b += b.stats().queries;
    for (std::size_t i = 0; i < la.size(); ++i) {
      differ += la[i] != lb[i];
      ++points;
      if (scan.gt[i]) {
        ++mover;
        mover_a += la[i] == Label::kDynamic;
        mover_b += lb[i] == Label::kDynamic;
      }
    }
  }
  const double recall_a = static_cast<double>(mover_a) / static_cast<double>(mover);
  const double recall_b = static_cast<double>(mover_b) / static_cast<double>(mover);
  MESSAGE("labels differ on " << 100.0 * static_cast<double>(differ) / static_cast<double>(points)
                              << " % of points; walker recall " << recall_a << " (every voxel) vs "
                              << recall_b << " (coarse-to-fine); queries " << queries_a << " vs "
                              << queries_b);
  CHECK(static_cast<double>(differ) < 0.01 * static_cast<double>(points));
  CHECK(recall_b > 0.9);
  CHECK(recall_b > recall_a - 0.03);
  CHECK(queries_b * 2 < queries_a);  // the point of it
}

TEST_CASE("a window of too few sweeps for K capped neighbours is unknown without a search") {
  const dlivo_test::Scene scene = walking_room();
  DetectorSettings s;  // K = 20, at most 6 per 0.1 s bin: four sweeps are needed
  StClassifier<float> classifier(s);
  ShortTermMap map;
  dlivo::search::TimedNeighbor nb[dlivo::search::kMaxKnn];
  dlivo::search::TimedKnnParams params;
  params.k = s.neighbourhood.k;
  params.max_per_bin = static_cast<int>(s.neighbourhood.max_bin_share * s.neighbourhood.k);
  params.max_radius = 10.0f;  // no distance limit: only the bins keep the search short
  for (int k = 0; k < 5; ++k) {
    const dlivo_test::Scan scan = dlivo_test::render(scene, k, 2);
    map.insert_scan(scan.points.data(), scan.times.data(), nullptr, scan.points.size(), scan.origin,
                    scan.end_time);
    std::size_t skipped = 0, searched = 0;
    for (std::size_t i = 0; i < scan.points.size(); i += 11) {
      const float t = map.local_time(scan.times[i]);
      const auto ev = classifier.evaluate(map, scan.points[i], t, scan.origin.cast<float>(), true);
      const int n = dlivo::search::timed_knn(map.grid(), scan.points[i], t, params, nb);
      if (n < params.k) CHECK(ev.state == PointState::kUnknown);  // the search agrees
      if (ev.neighbours == 0) {
        CHECK(ev.reason == Reason::kTooFewNeighbours);
        CHECK(n < params.k);
        ++skipped;
      } else {
        ++searched;
      }
    }
    CAPTURE(k);
    if (k < 2) CHECK(searched == 0);  // one or two sweeps touch at most 3 bins: 6 x 3 < 20
    if (k == 4) CHECK(skipped == 0);  // five sweeps can fill K
  }
}

TEST_CASE(
    "at the last retry a sparse neighbourhood at rest reads stable, a sparse mover does not") {
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 0.01f);
  auto jitter = [&] { return Eigen::Vector3f(noise(rng), noise(rng), noise(rng)); };
  const Eigen::Vector3f spot(20.0f, 0.0f, 0.0f);  // far: one return per sweep lands here
  const Eigen::Vector3f origin = Eigen::Vector3f::Zero();
  DetectorSettings s;
  StClassifier<float> classifier(s);
  auto read = [&](const ShortTermMap& map, bool last_try) {
    return classifier.evaluate(map, spot, map.local_time(1.0), origin, true, last_try);
  };

  SUBCASE("a spot at rest, one return per sweep: 10 neighbours in 10 bins") {
    const ShortTermMap map = dlivo_test::sweep_window(
        [&](int) { return std::vector<Eigen::Vector3f>{spot + jitter()}; });
    const auto before = read(map, false);
    CHECK(before.state == PointState::kUnknown);
    CHECK(before.reason == Reason::kTooFewNeighbours);
    CHECK(before.neighbours == 10);
    const auto last = read(map, true);
    CHECK(last.state == PointState::kStable);
    CHECK(last.reason == Reason::kSparseStable);
    DetectorSettings paper = s;
    paper.read_sparse_at_last_retry = false;
    StClassifier<float> discarding(paper);
    CHECK(discarding.evaluate(map, spot, map.local_time(1.0), origin, true, true).state ==
          PointState::kUnknown);
  }
  SUBCASE("only neighbours within the near threshold count, at any range") {
    // Four returns on the spot, five 0.45 m away: beyond the near threshold (0.35 m), within
    // the threshold at 20 m (0.6 m), which the regular rules use.
    const ShortTermMap map = dlivo_test::sweep_window([&](int k) {
      std::vector<Eigen::Vector3f> pts;
      if (k >= 6) pts.push_back(spot + jitter());
      if (k % 2 == 1) pts.push_back(spot + Eigen::Vector3f(0, 0.45f, 0) + jitter());
      return pts;
    });
    const auto last = read(map, true);
    CHECK(last.neighbours == 9);
    CHECK(last.state == PointState::kUnknown);
  }
  SUBCASE("a surface moving towards the sensor at 1 m/s: a few returns along its path") {
    const ShortTermMap map = dlivo_test::sweep_window([&](int k) {
      return std::vector<Eigen::Vector3f>{spot + Eigen::Vector3f(0.1f * (9 - k), 0, 0) + jitter()};
    });
    const auto last = read(map, true);
    CHECK(last.neighbours >= 5);  // the returns within the threshold: something to read
    CHECK(last.state == PointState::kUnknown);
  }
  SUBCASE("fewer than 5 neighbours, or all of one sweep, stay unknown") {
    const ShortTermMap few = dlivo_test::sweep_window([&](int k) {
      return k < 6 ? std::vector<Eigen::Vector3f>{} : std::vector<Eigen::Vector3f>{spot + jitter()};
    });
    CHECK(read(few, true).neighbours == 4);
    CHECK(read(few, true).state == PointState::kUnknown);
    // Every sweep holds something (elsewhere), so the window spans its bins and is searched.
    const ShortTermMap one_sweep = dlivo_test::sweep_window([&](int k) {
      std::vector<Eigen::Vector3f> pts{spot + Eigen::Vector3f(0, 5, 0)};
      if (k == 9)
        for (int i = 0; i < 8; ++i) pts.push_back(spot + Eigen::Vector3f(0, 0.05f * i, 0));
      return pts;
    });
    CHECK(read(one_sweep, true).neighbours == 6);  // the bin cap: 30 % of K
    CHECK(read(one_sweep, true).state == PointState::kUnknown);
  }
}
