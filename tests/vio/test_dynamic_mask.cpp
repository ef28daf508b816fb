// The dynamic mask (footprint queries against brute force, cell mask) and dynamic awareness of
// the visual map on a rendered scene with a mover: patches touched by projected dynamic LiDAR
// points are neither created nor used in the update.
#include <doctest/doctest.h>
#include <dlivo/camera.hpp>
#include <dlivo/vio/depth_map.hpp>
#include <dlivo/vio/dynamic_mask.hpp>
#include <dlivo/vio/visual_map.hpp>
#include <dlivo/vio/visual_update.hpp>

#include <cmath>
#include <vector>

#include "vio/render.hpp"

using dlivo::camera::Camera;
using dlivo::camera::RadTan;
using dlivo::vio::DynamicMask;

namespace {

const Camera<RadTan> kCamera(640, 480, 400, 400, 320, 240, {0, 0, 0, 0});

/// Rounded pixels of the points that project into the image (what the mask counts).
std::vector<Eigen::Vector2i> projected_pixels(const Eigen::Isometry3d& T_CW,
                                              const std::vector<Eigen::Vector3d>& points) {
  std::vector<Eigen::Vector2i> out;
  for (const auto& p : points) {
    Eigen::Vector2d u = Eigen::Vector2d::Zero();
    if (!kCamera.project(T_CW * p, u)) continue;
    const Eigen::Vector2i q(static_cast<int>(std::lround(u.x())),
                            static_cast<int>(std::lround(u.y())));
    if (q.x() < 0 || q.y() < 0 || q.x() >= 640 || q.y() >= 480) continue;
    out.push_back(q);
  }
  return out;
}

/// Brute force: projected dynamic pixels whose pixel square overlaps the footprint square.
int brute_force_count(const std::vector<Eigen::Vector2i>& pixels, const Eigen::Vector2d& u,
                      double half) {
  int n = 0;
  for (const auto& q : pixels)
    if (std::abs(q.x() - u.x()) <= half + 0.5 && std::abs(q.y() - u.y()) <= half + 0.5) ++n;
  return n;
}

/// A wall 3.2 m ahead of a camera at the origin looking along world x, and a mover 1.2 m in
/// front of it whose centre is at lateral offset `mover_y` [m].
vio_test::Scene scene_with_mover(double mover_y) {
  vio_test::Scene scene;
  vio_test::Quad wall;
  wall.origin = {3.2, 0, 0};
  wall.e1 = Eigen::Vector3d::UnitY();
  wall.e2 = Eigen::Vector3d::UnitZ();
  wall.texture_seed = 2;
  vio_test::Quad mover = wall;
  mover.origin = {2.0, mover_y, 0.1};
  mover.half_a = 0.25;
  mover.half_b = 0.45;
  mover.texture_seed = 7;
  mover.dynamic = true;
  scene.quads = {wall, mover};
  return scene;
}

struct Split {
  std::vector<Eigen::Vector3d> static_points, static_normals, dynamic_points;
};
Split split_returns(const vio_test::Returns& r) {
  Split s;
  for (std::size_t i = 0; i < r.points.size(); ++i) {
    if (r.dynamic[i]) {
      s.dynamic_points.push_back(r.points[i]);
    } else {
      s.static_points.push_back(r.points[i]);
      s.static_normals.push_back(r.normals[i]);
    }
  }
  return s;
}

}  // namespace

TEST_CASE("dynamic mask: footprint counts equal brute force, cell mask and image agree") {
  vio_test::Uniform uniform(17);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 400; ++i)
    points.emplace_back(uniform(-2, 2), uniform(-1.5, 1.5), uniform(-0.5, 4));  // some behind
  const Eigen::Isometry3d T_CW = Eigen::Isometry3d::Identity();
  DynamicMask mask;
  mask.build(kCamera, T_CW, points);
  const auto pixels = projected_pixels(T_CW, points);
  CHECK(mask.points() == static_cast<int>(pixels.size()));
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector2d u(uniform(-20, 660), uniform(-20, 500));
    const double half = uniform(0, 40);
    CHECK(mask.count_in(u, half) == brute_force_count(pixels, u, half));
  }
  std::vector<std::uint8_t> cells;
  int cols = 0, rows = 0;
  mask.cell_mask(32, cells, cols, rows);
  REQUIRE(cols == 20);
  REQUIRE(rows == 15);
  std::vector<std::uint8_t> expected(cells.size(), 0);
  for (const auto& q : pixels) expected[static_cast<std::size_t>(q.y() / 32 * 20 + q.x() / 32)] = 1;
  CHECK(cells == expected);
  dlivo::Image image;
  mask.to_image(4.0, image);
  REQUIRE(image.data.size() == 640u * 480u);
  for (int i = 0; i < 200; ++i) {
    const int x = static_cast<int>(uniform(0, 640)), y = static_cast<int>(uniform(0, 480));
    CHECK((image.at(x, y) == 255) == (brute_force_count(pixels, Eigen::Vector2d(x, y), 4.0) > 0));
  }
  // An empty mask touches nothing; rebuilding reuses the buffers.
  mask.build(kCamera, T_CW, std::vector<Eigen::Vector3d>{});
  CHECK_FALSE(mask.touches({320, 240}, 100));
  // LidarPoint containers work as well.
  std::vector<dlivo::LidarPoint> lidar(1);
  lidar[0].p = Eigen::Vector3f(0, 0, 2);
  mask.build(kCamera, T_CW, lidar);
  CHECK(mask.touches({320, 240}, 0.5));
  CHECK_FALSE(mask.touches({330, 240}, 5));
}

TEST_CASE("dynamic mask with a margin: each point covers a square of that metric half-size") {
  vio_test::Uniform uniform(23);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 60; ++i)
    points.emplace_back(uniform(-2, 2), uniform(-1.5, 1.5), uniform(0.8, 8));
  const double margin = 0.15;
  DynamicMask mask;
  mask.build(kCamera, Eigen::Isometry3d::Identity(), points, margin);
  CHECK(mask.points() ==
        static_cast<int>(projected_pixels(Eigen::Isometry3d::Identity(), points).size()));
  // Brute force: the covers of pixel (x, y) are the points within their square's half-size,
  // 400 px * margin / depth rounded up (the pinhole without distortion), clipped to the image.
  auto covers = [&](int x, int y) {
    int n = 0;
    for (const auto& p : points) {
      Eigen::Vector2d u = Eigen::Vector2d::Zero();
      if (!kCamera.project(p, u)) continue;
      const int px = static_cast<int>(std::lround(u.x())),
                py = static_cast<int>(std::lround(u.y()));
      if (px < 0 || py < 0 || px >= 640 || py >= 480) continue;
      const int half = static_cast<int>(std::ceil(400.0 * margin / p.z() - 1e-9));
      n += std::abs(x - px) <= half && std::abs(y - py) <= half;
    }
    return n;
  };
  for (int i = 0; i < 300; ++i) {
    const int x = static_cast<int>(uniform(0, 640)), y = static_cast<int>(uniform(0, 480));
    CHECK(mask.count_in(Eigen::Vector2d(x, y), 0.0) == covers(x, y));
  }
  // A point 2 m ahead covers 30 px to each side (400 * 0.15 / 2), and no more.
  mask.build(kCamera, Eigen::Isometry3d::Identity(),
             std::vector<Eigen::Vector3d>{Eigen::Vector3d(0, 0, 2)}, margin);
  CHECK(mask.touches({350, 240}, 0.0));
  CHECK(mask.touches({320, 270}, 0.0));
  CHECK_FALSE(mask.touches({351, 240}, 0.0));
  CHECK_FALSE(mask.touches({320, 209}, 0.0));
  // Without a margin the same point marks its pixel only.
  mask.build(kCamera, Eigen::Isometry3d::Identity(),
             std::vector<Eigen::Vector3d>{Eigen::Vector3d(0, 0, 2)});
  CHECK_FALSE(mask.touches({321, 240}, 0.0));
}

TEST_CASE("a mover's patches are kept out of the visual map and out of the update") {
  // Camera at the origin looking along world x (body = camera frame here).
  dlivo::vio::CameraFrame<Camera<RadTan>> frame;
  frame.camera = &kCamera;
  frame.T_WB = vio_test::look_at({0, 0, 0}, {1, 0, 0});
  const Eigen::Isometry3d T_CW = frame.T_CW();
  const double footprint = dlivo::vio::VisualMap<8, 3>::footprint(2);

  // Frame 0: the mover on the left (world +y is image left).
  const vio_test::Scene scene0 = scene_with_mover(0.5);
  dlivo::vio::ImagePyramid pyramid0(3);
  pyramid0.build(vio_test::to_u8(vio_test::render(kCamera, frame.T_WC(), scene0, 2)));
  frame.pyramid = &pyramid0;
  frame.index = 0;
  const Split lidar0 =
      split_returns(vio_test::lidar_returns(scene0, {0, 0, 0}, 0, 1.0, 0.6, 720, 128));
  REQUIRE(lidar0.dynamic_points.size() > 1000);
  DynamicMask mask0;
  mask0.build(kCamera, T_CW, lidar0.dynamic_points);
  const auto dynamic0 = projected_pixels(T_CW, lidar0.dynamic_points);

  dlivo::vio::VisualMap<8, 3> map;
  map.add_points(frame, lidar0.static_points, &lidar0.static_normals, &mask0);
  CHECK(map.stats().rejected_dynamic > 0);
  REQUIRE(map.size() > 50);
  int near_mover = 0;
  map.for_each([&](std::uint32_t, const auto& p) {
    Eigen::Vector2d u = Eigen::Vector2d::Zero();
    REQUIRE(kCamera.project(T_CW * p.position, u));
    // No patch of the map, at any level, is touched by a projected dynamic point.
    CHECK(brute_force_count(dynamic0, u, footprint) == 0);
    if (brute_force_count(dynamic0, u, 2 * footprint) > 0) ++near_mover;
    // Depth from static points only: every map point lies on the wall.
    CHECK(p.position.x() == doctest::Approx(3.2).epsilon(1e-9));
  });
  CHECK(near_mover > 0);  // points right next to the excluded band exist: the band is tight

  // Frame 1: the mover walked 0.9 m to the right, in front of points seen at frame 0.
  const vio_test::Scene scene1 = scene_with_mover(-0.4);
  dlivo::vio::ImagePyramid pyramid1(3);
  pyramid1.build(vio_test::to_u8(vio_test::render(kCamera, frame.T_WC(), scene1, 2)));
  frame.pyramid = &pyramid1;
  frame.index = 1;
  const Split lidar1 =
      split_returns(vio_test::lidar_returns(scene1, {0, 0, 0}, 0, 1.0, 0.6, 720, 128));
  DynamicMask mask1;
  mask1.build(kCamera, T_CW, lidar1.dynamic_points);
  dlivo::vio::DepthMap depth1;  // static points only: the mover hides nothing in it
  depth1.build(kCamera, T_CW, lidar1.static_points);
  const auto dynamic1 = projected_pixels(T_CW, lidar1.dynamic_points);

  std::vector<dlivo::vio::PhotometricTarget<8, 3>> unaware, aware;
  map.select(frame, nullptr, &depth1, unaware);
  int unaware_touched = 0;
  for (const auto& t : unaware) {
    Eigen::Vector2d u = Eigen::Vector2d::Zero();
    REQUIRE(kCamera.project(T_CW * t.p_W, u));
    if (brute_force_count(dynamic1, u, footprint) > 0) ++unaware_touched;
  }
  map.select(frame, &mask1, &depth1, aware);
  const int excluded = map.stats().excluded_dynamic;
  MESSAGE("targets without the mask " << unaware.size() << " (" << unaware_touched
                                      << " touched by the mover), with it " << aware.size() << " ("
                                      << excluded << " excluded)");
  // Without the mask the mover's pixels would enter the update; with it, none does.
  REQUIRE(unaware_touched > 5);
  CHECK(excluded == unaware_touched);
  CHECK(aware.size() + static_cast<std::size_t>(excluded) == unaware.size());
  for (const auto& t : aware) {
    Eigen::Vector2d u = Eigen::Vector2d::Zero();
    REQUIRE(kCamera.project(T_CW * t.p_W, u));
    CHECK(brute_force_count(dynamic1, u, footprint) == 0);
  }
  // The excluded targets are the ones the mover now hides: their patches would be outliers.
  dlivo::vio::VisualUpdate<8, 3> update;
  update.accumulate(frame, 0, unaware);
  double touched_rms = 0, clean_rms = 0;
  int touched = 0, clean = 0;
  for (std::size_t i = 0; i < unaware.size(); ++i) {
    const float rms = update.patch_rms()[i];
    if (std::isnan(rms)) continue;
    Eigen::Vector2d u = Eigen::Vector2d::Zero();
    REQUIRE(kCamera.project(T_CW * unaware[i].p_W, u));
    if (brute_force_count(dynamic1, u, 0.5 * 8) > 0) {
      touched_rms += rms;
      ++touched;
    } else if (brute_force_count(dynamic1, u, footprint) == 0) {
      clean_rms += rms;
      ++clean;
    }
  }
  REQUIRE(touched > 0);
  REQUIRE(clean > 0);
  MESSAGE("mean level-0 RMS: patches on the mover " << touched_rms / touched << ", clean "
                                                    << clean_rms / clean);
  // Same pose, same renderer: clean patches match to rounding; the mover's texture differs
  // from the wall's by tens of intensity levels (measured ~35).
  CHECK(clean_rms / clean < 1.0);
  CHECK(touched_rms / touched > 10.0);

  // New points are not created under the mover either.
  const std::size_t before = map.size();
  map.add_points(frame, lidar1.static_points, &lidar1.static_normals, &mask1);
  CHECK(map.size() >= before);
  map.for_each([&](std::uint32_t, const auto& p) {
    if (p.created != 1) return;
    Eigen::Vector2d u = Eigen::Vector2d::Zero();
    REQUIRE(kCamera.project(T_CW * p.position, u));
    CHECK(brute_force_count(dynamic1, u, footprint) == 0);
  });
}
