// Filter health: a state made wrong on purpose (a runaway velocity, a rolled attitude, a
// non-finite covariance) is detected, reported in EstimatorHealth, and the filter restarts
// from the last good pose so the trajectory after it stays close to the truth.
#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <vector>

#include <dlivo/lio/estimator.hpp>
#include <dlivo/sim/generator.hpp>

namespace divergence_test {

/// What to do to the state right after the update of scan `at`.
enum class Injection { kNone, kVelocity, kAttitude, kNonFinite };

struct Run {
  dlivo::lio::EstimatorHealth health;
  int restart_scan = -1;             ///< first scan after the injection that restarted
  double error_before = 0.0;         ///< largest position error before the injection [m]
  double error_after_restart = 0.0;  ///< largest error from 5 scans after the restart on [m]
  int scans = 0;
};

/// The estimator alone (every point used, as the pipeline does with detection off) over a
/// 7 s office walk without movers; the injection comes at 4 s, in full walking speed.
Run run(Injection injection) {
  dlivo::sim::SequenceSpec spec;
  spec.scene = "office";
  spec.motion = "walk";
  spec.seconds = 7.0;
  spec.camera = false;
  spec.movers = false;
  spec.seed = 5;
  dlivo::sim::Generator gen(spec);
  dlivo::lio::Estimator est(gen.calibration());
  const auto& imu = gen.imu().noisy;
  std::size_t next = 0;
  dlivo::sim::SimScan scan;
  dlivo::lio::Prediction pred;
  const int inject_at = 40;
  Run r;
  int restarts_seen = 0;
  for (int k = 0; k < gen.scan_count(); ++k) {
    gen.scan(k, scan);
    while (next < imu.size() && imu[next].stamp_ns <= scan.scan.end_ns) est.add_imu(imu[next++]);
    if (!est.predict(scan.scan, pred)) continue;
    est.update();
    est.insert_update_points();
    ++r.scans;
    if (est.health().restarts != restarts_seen) {
      restarts_seen = est.health().restarts;
      if (r.restart_scan < 0 && k > inject_at) r.restart_scan = k;
    }
    const double err = (est.pose().translation() - gen.pose_at(scan.scan.end_ns).p).norm();
    if (k <= inject_at) r.error_before = std::max(r.error_before, err);
    if (r.restart_scan >= 0 && k >= r.restart_scan + 5)
      r.error_after_restart = std::max(r.error_after_restart, err);
    if (k != inject_at || injection == Injection::kNone) continue;
    auto x = est.state();
    auto P = est.covariance();
    if (injection == Injection::kVelocity)
      x.get<dlivo::imu::Velocity>().vec() += Eigen::Vector3d(50.0, 0.0, 0.0);
    if (injection == Injection::kAttitude)
      x.get<dlivo::imu::Rotation>() = dlivo::manifold::SO3d(
          Eigen::Matrix3d(x.get<dlivo::imu::Rotation>().matrix() *
                          Eigen::AngleAxisd(0.5, Eigen::Vector3d::UnitX()).toRotationMatrix()));
    if (injection == Injection::kNonFinite) P(3, 3) = std::numeric_limits<double>::quiet_NaN();
    est.restore(x, P);
  }
  r.health = est.health();
  MESSAGE("injection " << static_cast<int>(injection) << ": restart at scan " << r.restart_scan
                       << ", error before " << r.error_before << " m, after restart "
                       << r.error_after_restart << " m, divergences " << r.health.divergences
                       << " (" << r.health.last_divergence << "), inconsistent scans "
                       << r.health.inconsistent_scans);
  return r;
}

}  // namespace divergence_test

using divergence_test::Injection;

TEST_CASE("divergence: a healthy walk raises no alarm") {
  const divergence_test::Run r = divergence_test::run(Injection::kNone);
  CHECK(r.health.divergences == 0);
  CHECK(r.health.restarts == 0);
  CHECK(r.health.inconsistent_scans == 0);
  CHECK(r.error_before < 0.02);  // measured 0.0063 m
}

TEST_CASE("divergence: a 50 m/s velocity is caught at the next scan and the filter restarts") {
  const divergence_test::Run r = divergence_test::run(Injection::kVelocity);
  CHECK(r.health.divergences >= 1);
  CHECK(r.health.restarts == r.health.divergences);
  CHECK(r.health.last_divergence.find("speed") != std::string::npos);
  CHECK(r.restart_scan == 41);          // the speed bound holds at the very next prediction
  CHECK(r.error_after_restart < 0.05);  // measured 0.0168 m
}

// A roll error, not a yaw error: under yaw alone the floor and ceiling still match and the
// walls pull the yaw back (0.5 rad of yaw was corrected by the update itself in 2 scans).
TEST_CASE("divergence: a rolled attitude is caught by the innovation and the filter restarts") {
  const divergence_test::Run r = divergence_test::run(Injection::kAttitude);
  CHECK(r.health.divergences >= 1);
  CHECK(r.health.inconsistent_scans >= 5);
  CHECK(r.restart_scan > 40);
  CHECK(r.restart_scan <= 46);    // five inconsistent scans in a row declare it (measured: 45)
  CHECK(r.health.restarts == 1);  // the restart fits the map: no second one, no new map
  CHECK(r.health.map_resets == 0);
  CHECK(r.error_after_restart < 0.05);  // measured 0.0164 m
}

TEST_CASE("divergence: a non-finite covariance is caught and replaced") {
  const divergence_test::Run r = divergence_test::run(Injection::kNonFinite);
  CHECK(r.health.divergences >= 1);
  CHECK(r.health.last_divergence.find("non-finite") != std::string::npos);
  CHECK(r.error_after_restart < 0.05);  // measured 0.0168 m
}

TEST_CASE("divergence: the warnings name the divergence and the restart") {
  dlivo::lio::EstimatorHealth h;
  CHECK(dlivo::lio::health_warnings(h).empty());
  h.divergences = 2;
  h.restarts = 2;
  h.last_divergence = "speed 51.0 m/s above 40.0 m/s";
  const auto w = dlivo::lio::health_warnings(h);
  REQUIRE(w.size() == 1);
  CHECK(w[0].find("diverged 2 times") != std::string::npos);
  CHECK(w[0].find("speed 51.0") != std::string::npos);
}
