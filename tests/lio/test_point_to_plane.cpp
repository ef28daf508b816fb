// Point-to-plane residuals: analytic pose Jacobians against central differences, and a
// Gauss-Newton loop with re-association that recovers a known offset between two scans.
#include <doctest/doctest.h>
#include <dlivo/lio/point_to_plane.hpp>

#include <random>

#define DLIVO_TEST_COUNT_ALLOCATIONS
#include "lidar/alloc_counter.hpp"
#include "lidar/box_scene.hpp"

namespace {

template <typename T>
Eigen::Matrix<T, 3, 3> exp_so3(const Eigen::Matrix<T, 3, 1>& w) {
  const T a = w.norm();
  if (a < T(1e-12)) return Eigen::Matrix<T, 3, 3>::Identity();
  return Eigen::AngleAxis<T>(a, w / a).toRotationMatrix();
}

/// A static scan from `pose`: points in the body frame (LiDAR = body here) with their planes.
struct StaticScan {
  std::vector<Eigen::Vector3f> body;
};

StaticScan static_scan(const Eigen::Isometry3d& pose, std::uint64_t seed, double noise) {
  struct Fixed {
    Eigen::Isometry3d T;
    Eigen::Isometry3d pose(double) const { return T; }
  } traj{pose};
  dlivo::test::BoxScene scene;
  dlivo::test::SpinningLidar lidar;
  lidar.range_noise = noise;
  const auto s =
      dlivo::test::render_scan(scene, traj, lidar, Eigen::Isometry3d::Identity(), 0.0, seed);
  StaticScan out;
  for (const auto& p : s.scan.points) out.body.push_back(p.p);
  return out;
}

}  // namespace

TEST_CASE_TEMPLATE("point-to-plane Jacobian equals central differences", T, float, double) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  // float: h = 1e-3 balances truncation (~h^2) against rounding (~eps / h)
  const T h = std::is_same_v<T, float> ? T(1e-3) : T(1e-6);
  const double tol = std::is_same_v<T, float> ? 2e-3 : 1e-7;
  for (int trial = 0; trial < 50; ++trial) {
    using V = Eigen::Matrix<T, 3, 1>;
    const V pb = (Eigen::Vector3d(u(rng), u(rng), u(rng)) * 8).cast<T>();
    const Eigen::Matrix<T, 3, 3> R =
        exp_so3<T>((Eigen::Vector3d(u(rng), u(rng), u(rng)) * 3).cast<T>());
    const V p = (Eigen::Vector3d(u(rng), u(rng), u(rng)) * 5).cast<T>();
    const V n = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized().cast<T>();
    const T d = static_cast<T>(u(rng));
    const auto J = dlivo::lio::point_to_plane_jacobian<T>(pb, R, n);
    for (int c = 0; c < 6; ++c) {
      V e = V::Zero();
      e[c % 3] = h;
      T rp, rm;
      if (c < 3) {
        rp = dlivo::lio::point_to_plane_residual<T>(pb, R * exp_so3<T>(e), p, n, d);
        rm = dlivo::lio::point_to_plane_residual<T>(pb, R * exp_so3<T>(V(-e)), p, n, d);
      } else {
        rp = dlivo::lio::point_to_plane_residual<T>(pb, R, V(p + e), n, d);
        rm = dlivo::lio::point_to_plane_residual<T>(pb, R, V(p - e), n, d);
      }
      const double numeric = (double(rp) - double(rm)) / (2.0 * double(h));
      CHECK(std::abs(numeric - double(J(0, c))) < tol * (1.0 + std::abs(numeric)));
    }
  }
}

TEST_CASE("Gauss-Newton with re-association recovers a known offset between two scans") {
  Eigen::Isometry3d A = Eigen::Isometry3d::Identity();
  A.translation() = Eigen::Vector3d(0.2, -0.3, 0.1);
  const auto first = static_scan(A, 1, 0.01);
  dlivo::map::VoxelMapSettings ms;
  ms.voxel_size = 0.5;
  dlivo::map::VoxelMap map(ms);
  std::vector<Eigen::Vector3f> world;
  for (const auto& p : first.body) world.push_back((A * p.cast<double>()).cast<float>());
  map.insert(world, A.translation());

  // the second scan is taken 15 cm and 4 degrees away
  Eigen::Isometry3d B = A;
  B.translation() += Eigen::Vector3d(0.12, -0.07, 0.05);
  B.linear() = A.linear() * exp_so3<double>(Eigen::Vector3d(0.01, -0.02, 0.065));
  const auto second = static_scan(B, 2, 0.01);

  dlivo::lio::PointToPlane p2p;
  Eigen::Matrix3d R = A.linear();
  Eigen::Vector3d p = A.translation();
  int iterations = 0;
  for (; iterations < 30; ++iterations) {
    const auto& eq = p2p.associate(
        map, second.body.size(),
        [&](std::size_t i) -> const Eigen::Vector3f& { return second.body[i]; }, R, p);
    REQUIRE(eq.count > 1000);
    const Eigen::Matrix<double, 6, 1> dx = eq.H.ldlt().solve(-eq.b);
    R = R * exp_so3<double>(dx.head<3>());
    p += dx.tail<3>();
    if (dx.norm() < 1e-5) break;
  }
  const double dp = (p - B.translation()).norm();
  const double dtheta = Eigen::AngleAxisd(R.transpose() * B.linear()).angle();
  MESSAGE("recovered offset after " << iterations << " iterations: " << dp * 1000 << " mm, "
                                    << dtheta * 180 / M_PI << " deg");
  // ~10k residuals of 1 cm noise against a 1 cm noisy map: a millimetre-level solution
  CHECK(dp < 0.005);
  CHECK(dtheta < 0.1 * M_PI / 180);
  CHECK(iterations < 30);
  CHECK(p2p.matches().size() == static_cast<std::size_t>(p2p.normal_equations().count));

  // warm: a second association at the same size allocates nothing
  dlivo::test::AllocationCounter counter;
  p2p.associate(
      map, second.body.size(),
      [&](std::size_t i) -> const Eigen::Vector3f& { return second.body[i]; }, R, p);
  CHECK(counter.count() == 0);
}

TEST_CASE("an empty map or empty scan gives an empty system") {
  dlivo::map::VoxelMap map;
  dlivo::lio::PointToPlane p2p;
  std::vector<Eigen::Vector3f> pts{{1, 2, 3}};
  const auto& eq = p2p.associate(
      map, pts.size(), [&](std::size_t i) -> const Eigen::Vector3f& { return pts[i]; },
      Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero());
  CHECK(eq.count == 0);
  CHECK(eq.H.isZero());
  dlivo::lio::PointToPlaneSettings bad;
  bad.num_neighbors = 2;
  CHECK_THROWS_AS(dlivo::lio::PointToPlane{bad}, dlivo::Error);
}

TEST_CASE("re-association keeps unchanged neighbourhoods and equals a fresh search") {
  Eigen::Isometry3d A = Eigen::Isometry3d::Identity();
  A.translation() = Eigen::Vector3d(0.2, -0.3, 0.1);
  const auto first = static_scan(A, 1, 0.01);
  dlivo::map::VoxelMap map;
  std::vector<Eigen::Vector3f> world;
  for (const auto& p : first.body) world.push_back((A * p.cast<double>()).cast<float>());
  map.insert(world, A.translation());
  const auto second = static_scan(A, 2, 0.01);
  auto point_of = [&](std::size_t i) -> const Eigen::Vector3f& { return second.body[i]; };

  // A pose walking away in steps of 1.5 mm and 0.02 degrees: the kept neighbourhoods are
  // judged against where they were searched, not against the previous step.
  dlivo::lio::PointToPlane kept;
  Eigen::Matrix3d R = A.linear();
  Eigen::Vector3d p = A.translation();
  std::size_t reused = 0, reselected = 0, total = 0;
  for (int step = 0; step < 40; ++step) {
    const auto& eq = kept.associate(map, second.body.size(), point_of, R, p);
    dlivo::lio::PointToPlane fresh;
    const auto& ref = fresh.associate(map, second.body.size(), point_of, R, p);
    CHECK(fresh.reused_neighbourhoods() == 0);
    REQUIRE(kept.matches().size() == fresh.matches().size());
    bool same = true;
    for (std::size_t m = 0; m < kept.matches().size(); ++m) {
      const auto& a = kept.matches()[m];
      const auto& b = fresh.matches()[m];
      same = same && a.point == b.point && (a.normal - b.normal).norm() < 1e-5f &&
             std::abs(a.offset - b.offset) < 1e-5f && std::abs(a.residual - b.residual) < 1e-6f &&
             std::abs(a.weight - b.weight) <= 1e-4f * b.weight;
    }
    CHECK(same);
    CHECK((eq.H - ref.H).norm() <= 1e-6 * ref.H.norm());
    CHECK((eq.b - ref.b).norm() <= 1e-6 * ref.b.norm() + 1e-9);
    if (step > 0) reused += kept.reused_neighbourhoods();
    if (step > 0) reselected += kept.reselected_neighbourhoods();
    total += second.body.size();
    p += Eigen::Vector3d(0.0012, -0.0006, 0.0006);
    R = R * exp_so3<double>(Eigen::Vector3d(0.0, 0.0, 0.00035));
  }
  MESSAGE("neighbourhoods kept: " << reused << " of " << total << ", re-selected: " << reselected);
  CHECK(reused > total / 10);
  CHECK(reselected > 0);

  // A changed map invalidates every kept neighbourhood.
  map.insert(std::vector<Eigen::Vector3f>{Eigen::Vector3f(50, 50, 50)}, A.translation());
  kept.associate(map, second.body.size(), point_of, R, p);
  CHECK(kept.reused_neighbourhoods() == 0);
}

TEST_CASE(
    "re-selection among the kept map points equals a fresh search, and more spares reuse more") {
  Eigen::Isometry3d A = Eigen::Isometry3d::Identity();
  const auto first = static_scan(A, 3, 0.01);
  dlivo::map::VoxelMap map;
  map.insert(first.body, A.translation());
  const auto second = static_scan(A, 4, 0.01);
  auto point_of = [&](std::size_t i) -> const Eigen::Vector3f& { return second.body[i]; };
  // Moves of 4 mm and 0.1 degrees between associations, back and forth: mostly more than half
  // the gap to the 11th neighbour, mostly less than half the gap to a few more.
  auto reselected_with = [&](int spares) {
    dlivo::lio::PointToPlaneSettings s;
    s.spare_neighbors = spares;
    dlivo::lio::PointToPlane kept(s);
    std::size_t reselected = 0;
    for (int step = 0; step < 24; ++step) {
      const double phase = (step % 6 < 3 ? step % 6 : 6 - step % 6);
      const Eigen::Vector3d p(0.004 * phase, -0.002 * phase, 0.001 * phase);
      const Eigen::Matrix3d R = exp_so3<double>(Eigen::Vector3d(0.0, 0.0, 0.0017 * phase));
      const auto& eq = kept.associate(map, second.body.size(), point_of, R, p);
      dlivo::lio::PointToPlane fresh(s);
      const auto& ref = fresh.associate(map, second.body.size(), point_of, R, p);
      REQUIRE(kept.matches().size() == fresh.matches().size());
      for (std::size_t m = 0; m < kept.matches().size(); ++m) {
        const auto& a = kept.matches()[m];
        const auto& b = fresh.matches()[m];
        REQUIRE(a.point == b.point);
        REQUIRE((a.normal - b.normal).norm() < 1e-6f);
        REQUIRE(std::abs(a.offset - b.offset) < 1e-6f);
        REQUIRE(std::abs(a.weight - b.weight) <= 1e-5f * b.weight);
      }
      CHECK((eq.H - ref.H).norm() <= 1e-9 * ref.H.norm());
      reselected += kept.reselected_neighbourhoods();
    }
    return reselected;
  };
  const std::size_t one_spare = reselected_with(0);
  const std::size_t four_spares = reselected_with(4);
  MESSAGE("re-selected with 1 spare neighbour: " << one_spare << ", with 4: " << four_spares);
  CHECK(four_spares > one_spare + second.body.size());
}

TEST_CASE("a sparse map's neighbourhoods are searched again when the query leaves its voxel") {
  // Neighbours farther than the voxel ring reaches: a query in the next voxel searches another
  // ring and may find other neighbours, so crossing a voxel face must end the reuse.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<float> u(-4.0f, 4.0f);
  std::vector<Eigen::Vector3f> world(2000);
  for (auto& w : world) w = Eigen::Vector3f(u(rng), u(rng), 0.0f);  // sparse, on z = 0
  dlivo::map::VoxelMapSettings ms;
  ms.voxel_size = 0.25;  // the ring reaches 0.25 to 0.375 m, the tenth neighbour ~0.3 m
  dlivo::map::VoxelMap map(ms);
  map.insert(world, Eigen::Vector3d::Zero());
  dlivo::lio::PointToPlaneSettings s;
  s.max_neighbor_distance = 3.0;
  s.plane.max_distance = 0.5;
  std::vector<Eigen::Vector3f> body;
  for (float x = -2.0f; x <= 2.0f; x += 0.173f)  // at every offset to the voxel faces
    for (float y = -2.0f; y <= 2.0f; y += 0.131f) body.emplace_back(x, y, 0.01f);
  auto point_of = [&](std::size_t i) -> const Eigen::Vector3f& { return body[i]; };
  dlivo::lio::PointToPlane kept(s);
  std::size_t reused = 0;
  bool same = true;
  for (int step = 0; step < 60; ++step) {
    const Eigen::Vector3d p(0.004 * step, 0.0015 * step, 0.0);
    kept.associate(map, body.size(), point_of, Eigen::Matrix3d::Identity(), p);
    dlivo::lio::PointToPlane fresh(s);
    fresh.associate(map, body.size(), point_of, Eigen::Matrix3d::Identity(), p);
    reused += kept.reused_neighbourhoods();
    same = same && kept.matches().size() == fresh.matches().size();
    for (std::size_t m = 0; same && m < kept.matches().size(); ++m)
      same = kept.matches()[m].point == fresh.matches()[m].point &&
             std::abs(kept.matches()[m].weight - fresh.matches()[m].weight) <=
                 1e-4f * fresh.matches()[m].weight;
  }
  CHECK(reused > 0);
  CHECK(same);
}
