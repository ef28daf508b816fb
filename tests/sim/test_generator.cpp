// The generator's ground truth: points lie on the surfaces at their own time, labels name the
// mover that was hit, intensity comes from the texture, and a spec fully determines the output.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <dlivo/sim/generator.hpp>

using namespace dlivo::sim;

namespace {
SequenceSpec spec_of(const char* scene, const char* lidar, const char* motion, double seconds) {
  SequenceSpec s;
  s.scene = scene;
  s.lidar = lidar;
  s.motion = motion;
  s.seconds = seconds;
  s.seed = 5;
  s.camera = false;
  return s;
}

/// Check every `stride`-th point of scan k; returns the number of dynamic points checked.
int check_scan(Generator& gen, int k, int stride) {
  SimScan s;
  gen.scan(k, s);
  REQUIRE(s.labels.size() == s.scan.points.size());
  REQUIRE(s.instances.size() == s.scan.points.size());
  REQUIRE(s.world_clean.size() == s.scan.points.size());
  const World& world = gen.world();
  const auto& ls = gen.lidar().settings();
  int dynamic = 0;
  double noise_sq = 0;
  int n = 0;
  Hit hit;
  for (std::size_t i = 0; i < s.scan.points.size(); i += static_cast<std::size_t>(stride)) {
    const dlivo::LidarPoint& pt = s.scan.points[i];
    const double t = gen.seconds_of(s.scan.start_ns) + pt.t;
    const Eigen::Vector3d pw = s.world_clean[i].cast<double>();
    const MoverSnapshot& snap = gen.movers_at(t);
    // float storage of coordinates up to ~100 m: 1e-5 m of rounding.
    const double tol = 1e-5 * std::max(1.0, pw.norm() / 10.0);
    if (s.labels[i] == 1) {
      int instance = 0;
      CHECK(snap.surface_distance(pw, &instance) < tol);
      CHECK(instance == s.instances[i]);
      ++dynamic;
    } else {
      REQUIRE(s.labels[i] == 0);
      CHECK(s.instances[i] == 0);
      CHECK(world.scene.surface_distance(pw) < tol);
    }
    // Re-cast from the LiDAR at the point's time: same surface, intensity from its texture.
    const Eigen::Isometry3d T_WL =
        gen.trajectory().at(t).pose() * gen.calibration().lidar.T_imu_lidar;
    const Eigen::Vector3d o = T_WL.translation();
    const double r_clean = (pw - o).norm();
    REQUIRE(world.intersect(snap, o, (pw - o) / r_clean, 1e-4, 1e3, hit));
    CHECK(hit.t == doctest::Approx(r_clean).epsilon(1e-5));
    CHECK(pt.intensity == doctest::Approx(255.0f * luminance(hit.color())).epsilon(1e-4));
    // The measured point is the clean one along the same ray plus range noise.
    const Eigen::Vector3d pl = pt.p.cast<double>();
    CHECK((pl.normalized() - T_WL.linear().transpose() * (pw - o) / r_clean).norm() < 1e-5);
    CHECK(r_clean >= ls.min_range);
    CHECK(r_clean <= ls.max_range);
    noise_sq += (pl.norm() - r_clean) * (pl.norm() - r_clean);
    ++n;
  }
  REQUIRE(n > 100);
  CHECK(std::sqrt(noise_sq / n) == doctest::Approx(ls.range_noise).epsilon(0.1));
  return dynamic;
}
}  // namespace

TEST_CASE("office walk with OS1-32: points on surfaces, labels on movers") {
  Generator gen(spec_of("office", "os1-32", "walk", 3.0));
  CHECK(gen.scan_count() == 30);
  int dynamic = 0;
  for (int k : {0, 14, 29}) dynamic += check_scan(gen, k, 3);
  CHECK(dynamic > 100);
}

TEST_CASE("every LiDAR in every scene gives its documented point count") {
  struct Case {
    const char* scene;
    const char* lidar;
    const char* motion;
    std::size_t rays;
    double min_share;  ///< returns / rays: closed rooms return everything
  };
  const Case cases[] = {
      {"office", "os1-32", "walk", 32768, 1.0},    {"office", "avia", "walk", 24000, 1.0},
      {"office", "mid360", "walk", 20000, 1.0},    {"corridor", "os1-32", "walk", 32768, 1.0},
      {"poster_wall", "avia", "walk", 24000, 0.5}, {"street", "mid360", "drive", 20000, 0.3}};
  for (const Case& c : cases) {
    CAPTURE(c.scene);
    CAPTURE(c.lidar);
    Generator gen(spec_of(c.scene, c.lidar, c.motion, 2.0));
    SimScan s;
    gen.scan(12, s);
    CHECK(s.scan.points.size() <= c.rays);
    CHECK(static_cast<double>(s.scan.points.size()) >= c.min_share * static_cast<double>(c.rays));
    CHECK(s.scan.end_ns - s.scan.start_ns == 100000000);
    CHECK(s.scan.start_ns == 1700000000000000000 + 12 * 100000000LL);
  }
}

TEST_CASE("street drive and crowd: moving cars and pedestrians are labelled on their surfaces") {
  SequenceSpec spec = spec_of("street", "avia", "drive", 4.0);
  spec.crowd = true;
  Generator gen(spec);
  int dynamic = 0;
  for (int k : {15, 30}) dynamic += check_scan(gen, k, 5);
  CHECK(dynamic > 50);
}

TEST_CASE("the crowd option fills a large part of the view") {
  SequenceSpec spec = spec_of("office", "os1-32", "walk", 6.0);
  double share_plain = 0, share_crowd = 0;
  for (bool crowd : {false, true}) {
    spec.crowd = crowd;
    Generator gen(spec);
    SimScan s;
    std::size_t dyn = 0, all = 0;
    for (int k = 5; k < 60; k += 6) {
      gen.scan(k, s);
      for (auto l : s.labels) dyn += l;
      all += s.labels.size();
    }
    (crowd ? share_crowd : share_plain) = static_cast<double>(dyn) / static_cast<double>(all);
  }
  MESSAGE("dynamic share: plain " << share_plain << ", crowd " << share_crowd);
  CHECK(share_crowd > 2.0 * share_plain);
  CHECK(share_crowd > 0.1);
}

TEST_CASE("the dense crowd option fills most of every scan") {
  SequenceSpec spec = spec_of("office", "os1-32", "walk", 4.0);
  spec.dense_crowd = true;
  Generator gen(spec);
  SimScan s;
  double lowest = 1.0;
  for (int k = 5; k < 40; k += 5) {
    gen.scan(k, s);
    std::size_t dyn = 0;
    for (auto l : s.labels) dyn += l;
    lowest = std::min(lowest, static_cast<double>(dyn) / static_cast<double>(s.labels.size()));
  }
  MESSAGE("lowest mover share of the dense crowd's scans: " << lowest);
  CHECK(lowest > 0.5);
  CHECK(check_scan(gen, 20, 7) > 500);  // the crowd's returns lie on the right surfaces
}

TEST_CASE("a spec fully determines the output, in any generation order") {
  SequenceSpec spec = spec_of("office", "mid360", "walk", 0.5);
  spec.camera = true;
  spec.crowd = true;
  auto same_points = [](const SimScan& x, const SimScan& y) {
    return x.scan.points.size() == y.scan.points.size() &&
           std::equal(x.scan.points.begin(), x.scan.points.end(), y.scan.points.begin(),
                      [](const dlivo::LidarPoint& p, const dlivo::LidarPoint& q) {
                        return p.p == q.p && p.intensity == q.intensity && p.t == q.t;
                      });
  };
  const Sequence a = generate(spec), b = generate(spec);
  REQUIRE(a.scans.size() == 5u);
  for (std::size_t k = 0; k < a.scans.size(); ++k) {
    CHECK(same_points(a.scans[k], b.scans[k]));
    CHECK(a.scans[k].labels == b.scans[k].labels);
    CHECK(a.images[k].data == b.images[k].data);
  }
  bool same_imu = a.imu.noisy.size() == b.imu.noisy.size();
  for (std::size_t i = 0; same_imu && i < a.imu.noisy.size(); ++i)
    same_imu =
        a.imu.noisy[i].accel == b.imu.noisy[i].accel && a.imu.noisy[i].gyro == b.imu.noisy[i].gyro;
  CHECK(same_imu);
  // Scan 3 generated first by a fresh generator equals the in-sequence scan 3.
  Generator gen(spec);
  SimScan s3;
  gen.scan(3, s3);
  CHECK(same_points(s3, a.scans[3]));
  // A different seed changes the noise.
  spec.seed += 1;
  Generator other(spec);
  SimScan o3;
  other.scan(3, o3);
  CHECK(o3.scan.points.size() > 0u);
  CHECK_FALSE(same_points(o3, s3));
}

TEST_CASE("bad specs are rejected with a message") {
  CHECK_THROWS_AS(Generator(spec_of("office", "os1-32", "drive", 1.0)), dlivo::Error);
  CHECK_THROWS_AS(Generator(spec_of("moon", "os1-32", "walk", 1.0)), dlivo::Error);
  CHECK_THROWS_AS(Generator(spec_of("office", "hdl-64", "walk", 1.0)), dlivo::Error);
  CHECK_THROWS_AS(Generator(spec_of("office", "os1-32", "walk", 0.0)), dlivo::Error);
}
