// StableReadings and the detector's reuse of stable readings: a record expires after max_age
// frames, a non-stable reading drops it, and reusing readings leaves the labels of a walking
// pedestrian's scene as they are when every query voxel is read at every frame.
#include <doctest/doctest.h>
#include <dlivo/dynamic/detector.hpp>
#include <dlivo/dynamic/stable_readings.hpp>

#include <vector>

#include "scene_fixture.hpp"

using dlivo::VoxelKey;
using dlivo::dynamic::StableReadings;

TEST_CASE("a stable reading is fresh for max_age frames, a non-stable one clears it") {
  StableReadings r;
  const VoxelKey a{1, 2, 3}, b{-4, 0, 7};
  r.record(a, 10, true);
  CHECK(r.fresh(a, 10, 3));
  CHECK(r.fresh(a, 13, 3));
  CHECK_FALSE(r.fresh(a, 14, 3));
  CHECK_FALSE(r.fresh(b, 10, 3));
  r.record(a, 12, false);
  CHECK_FALSE(r.fresh(a, 12, 3));
  r.record(a, 20, true);
  r.record(b, 24, true);
  r.prune(25, 3);  // a is 5 frames old, b 1
  CHECK(r.size() == 1);
  CHECK(r.fresh(b, 25, 3));
  CHECK_FALSE(r.fresh(a, 25, 10));  // pruned: gone whatever the age asked
}

TEST_CASE("reusing stable readings keeps the labels of a walking pedestrian's scene") {
  dlivo_test::Scene scene;
  scene.obstacles.push_back({{2.0, 1.5, 0.0}, {3.0, 2.5, 1.0}});
  scene.movers.push_back(dlivo_test::walker({-3.0, 2.0}, {3.0, 0.5}, 1.2, 0.0));
  scene.movers.push_back(dlivo_test::walker({3.0, -2.0}, {-2.5, -1.0}, 0.8, 0.5));
  dlivo::dynamic::DetectorSettings with, without;
  without.reuse.max_age = 0;
  dlivo::dynamic::DynamicDetector<> a(with), b(without);
  std::vector<dlivo::dynamic::Label> la, lb;
  std::size_t differ = 0, movers = 0, found_a = 0, found_b = 0, reused = 0, full_a = 0, full_b = 0;
  for (int k = 0; k < 30; ++k) {
    const auto scan = dlivo_test::render(scene, k);
    a.classify(scan.view(static_cast<std::uint64_t>(k)), la);
    b.classify(scan.view(static_cast<std::uint64_t>(k)), lb);
    reused += a.stats().reused;
    full_a += a.stats().queries;
    full_b += b.stats().queries;
    CHECK(b.stats().reused == 0);
    if (k < 10) continue;
    for (std::size_t i = 0; i < la.size(); ++i) {
      differ += la[i] != lb[i];
      if (!scan.gt[i]) continue;
      ++movers;
      found_a += la[i] == dlivo::dynamic::Label::kDynamic;
      found_b += lb[i] == dlivo::dynamic::Label::kDynamic;
    }
  }
  MESSAGE("reused " << reused << " of " << reused + full_a << " query voxels; full evaluations "
                    << full_a << " vs " << full_b << "; labels differ on " << differ
                    << " points; mover recall " << double(found_a) / movers << " vs "
                    << double(found_b) / movers);
  CHECK(double(full_a) < 0.7 * double(full_b));  // static structure keeps its reading
  REQUIRE(movers > 1000);
  // Reuse may move a label at a voxel's edge, not a mover's worth of them.
  CHECK(double(found_a) >= 0.99 * double(found_b));
  CHECK(double(differ) < 0.002 * double(20 * 32768));
}
