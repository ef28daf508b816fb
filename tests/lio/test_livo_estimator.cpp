// The estimator over the LIVO state (inverse exposure time appended): the LIO alone is
// unchanged by the extra column, tau starts at its setting and is updated by further models
// (update_with), motion_offset gives the body motion to an image stamped inside a scan, and
// predict_to steps the state to a measurement without a scan.
#include <doctest/doctest.h>
#include <dlivo/lio/estimator.hpp>
#include <dlivo/sim/generator.hpp>

#include <cmath>
#include <vector>

namespace {

dlivo::sim::SequenceSpec walk(double seconds) {
  dlivo::sim::SequenceSpec spec;
  spec.scene = "office";
  spec.lidar = "os1-32";
  spec.motion = "walk";
  spec.seconds = seconds;
  spec.camera = false;
  spec.seed = 7;
  return spec;
}

/// Feeds scans 0..n-1 of `gen` to `est` with the LIO update; calls after(k) after each.
template <class Estimator, class After>
void run_lio(dlivo::sim::Generator& gen, Estimator& est, int n, After&& after) {
  dlivo::lio::Prediction pred;
  dlivo::sim::SimScan sim;
  const auto& imu = gen.imu().noisy;
  std::size_t next = 0;
  for (int k = 0; k < n; ++k) {
    gen.scan(k, sim);
    while (next < imu.size() && imu[next].stamp_ns <= sim.scan.end_ns + 5'000'000)
      est.add_imu(imu[next++]);
    if (!est.predict(sim.scan, pred)) continue;
    if (!est.update().map_initialised) est.insert_update_points();
    after(k, sim);
  }
}

}  // namespace

TEST_CASE("the exposure column leaves the LIO unchanged and only widens tau's variance") {
  dlivo::sim::Generator gen(walk(3.0));
  dlivo::lio::Estimator lio(gen.calibration());
  dlivo::lio::LivoEstimator livo(gen.calibration());
  std::vector<Eigen::Isometry3d> a, b;
  run_lio(gen, lio, gen.scan_count(), [&](int, const auto&) { a.push_back(lio.pose()); });
  run_lio(gen, livo, gen.scan_count(), [&](int, const auto&) { b.push_back(livo.pose()); });
  REQUIRE(a.size() == b.size());
  REQUIRE(a.size() > 20);
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i)
    worst =
        std::max(worst, (a[i].translation() - b[i].translation()).norm() +
                            Eigen::AngleAxisd(a[i].linear().transpose() * b[i].linear()).angle());
  CHECK(worst < 1e-9);  // rounding only: the extra column has no LiDAR rows
  CHECK(lio.exposure() == 1.0);
  CHECK(livo.exposure() == doctest::Approx(livo.settings().init_exposure));
  // tau has no rows either: its variance is the initial one plus the random walk.
  constexpr int o = dlivo::imu::ImuExposureState::offset<dlivo::imu::InverseExposure>();
  const auto& s = livo.settings();
  const double elapsed = dlivo::seconds_between(gen.scan_start_ns(0), livo.stamp_ns());
  const double expected = s.init_exposure_std * s.init_exposure_std +
                          s.exposure_random_walk * s.exposure_random_walk * elapsed;
  CHECK(livo.covariance()(o, o) == doctest::Approx(expected).epsilon(0.05));
}

TEST_CASE("update_with runs further models on the LIO posterior; restore undoes them") {
  dlivo::sim::Generator gen(walk(1.5));
  dlivo::lio::LivoEstimator est(gen.calibration());
  run_lio(gen, est, gen.scan_count(), [](int, const auto&) {});
  REQUIRE(est.initialised());
  const auto x0 = est.state();
  const auto P0 = est.covariance();
  constexpr int o = dlivo::imu::ImuExposureState::offset<dlivo::imu::InverseExposure>();
  const double prior_var = P0(o, o), meas_var = 0.01 * 0.01, measured = 1.3;
  // A direct measurement of tau: the posterior is the variance-weighted mean.
  auto tau_model = [&](const dlivo::imu::ImuExposureState& x, auto& eq) {
    const double r = x.get<dlivo::imu::InverseExposure>()[0] - measured;
    eq.add(o, Eigen::Matrix<double, 1, 1>::Ones(), r, 1.0 / meas_var);
  };
  const auto report = est.update_with(3, 1, tau_model);
  REQUIRE(report.updated);
  const double expected = 1.0 + (measured - 1.0) * prior_var / (prior_var + meas_var);
  CHECK(est.exposure() == doctest::Approx(expected).epsilon(1e-6));
  CHECK(est.covariance()(o, o) ==
        doctest::Approx(prior_var * meas_var / (prior_var + meas_var)).epsilon(1e-6));
  // The pose is uncorrelated with tau here: it must not move.
  CHECK((est.pose().translation() - x0.get<dlivo::imu::Position>().vec()).norm() < 1e-12);
  est.restore(x0, P0);
  CHECK(est.exposure() == doctest::Approx(1.0));
  CHECK(est.covariance()(o, o) == doctest::Approx(prior_var));
}

TEST_CASE("motion_offset is the IMU-propagated body motion inside the last scan") {
  dlivo::sim::Generator gen(walk(3.0));
  dlivo::lio::LivoEstimator est(gen.calibration());
  int checked = 0;
  double worst_p = 0.0, worst_r = 0.0;
  run_lio(gen, est, gen.scan_count(), [&](int k, const dlivo::sim::SimScan& sim) {
    if (k < 15) return;  // walking by then
    CHECK(est.motion_offset(est.stamp_ns()).isApprox(Eigen::Isometry3d::Identity(), 1e-12));
    for (const double f : {0.0, 0.3, 0.7}) {
      const dlivo::TimeNs t =
          sim.scan.start_ns + static_cast<dlivo::TimeNs>(f * (sim.scan.end_ns - sim.scan.start_ns));
      const auto pe = gen.pose_at(sim.scan.end_ns), pt = gen.pose_at(t);
      const Eigen::Matrix3d R_true = pe.q.toRotationMatrix().transpose() * pt.q.toRotationMatrix();
      const Eigen::Vector3d p_true = pe.q.conjugate() * (pt.p - pe.p);
      const Eigen::Isometry3d off = est.motion_offset(t);
      worst_p = std::max(worst_p, (off.translation() - p_true).norm());
      worst_r = std::max(worst_r, Eigen::AngleAxisd(off.linear().transpose() * R_true).angle());
      ++checked;
    }
  });
  MESSAGE("motion offset inside a scan: worst " << worst_p * 1e3 << " mm, " << worst_r * 180 / M_PI
                                                << " deg");
  REQUIRE(checked > 30);
  // Over at most 100 ms the walk moves ~12 cm; the IMU track knows it to the filter's
  // velocity error (1-3 cm/s) times 0.1 s: measured worst 2.7 mm / 0.052 deg over 45
  // offsets (0.4 px at 3 m for f = 400 px). A track without the IMU (constant pose) would be
  // off by the whole motion, 12 cm / 2 deg.
  CHECK(worst_p < 5e-3);
  CHECK(worst_r * 180 / M_PI < 0.1);
}

TEST_CASE("predict_to steps the state to a time without a scan, where only update_with runs") {
  dlivo::sim::Generator gen(walk(3.0));  // walking from 1.5 s on
  dlivo::lio::LivoEstimator est(gen.calibration());
  CHECK_FALSE(est.predict_to(gen.scan_end_ns(0)));  // not initialised
  run_lio(gen, est, gen.scan_count() - 2, [](int, const auto&) {});
  REQUIRE(est.initialised());
  // The IMU was fed to 5 ms past the last scan end: 50 ms later is out of its reach.
  const dlivo::TimeNs before = est.stamp_ns();
  const dlivo::TimeNs t = before + 50'000'000;
  CHECK_FALSE(est.predict_to(t));
  CHECK(est.stamp_ns() == before);
  for (const dlivo::ImuSample& s : gen.imu().noisy)
    if (s.stamp_ns > before + 5'000'000 && s.stamp_ns <= t + 10'000'000) est.add_imu(s);
  const Eigen::Isometry3d T_before = est.pose();
  REQUIRE(est.predict_to(t));
  CHECK(est.stamp_ns() == t);
  CHECK_FALSE(est.predict_to(t));  // already there
  // The IMU prediction over 50 ms of walking: the truth's motion to within a few mm.
  const auto truth_before = gen.pose_at(before), truth_t = gen.pose_at(t);
  const Eigen::Vector3d moved_true = truth_before.q.conjugate() * (truth_t.p - truth_before.p);
  const Eigen::Vector3d moved =
      T_before.linear().transpose() * (est.pose().translation() - T_before.translation());
  MESSAGE("predict_to over 50 ms: moved " << moved_true.norm() * 1e3 << " mm, off by "
                                          << (moved - moved_true).norm() * 1e3 << " mm");
  CHECK(moved_true.norm() > 0.02);
  CHECK((moved - moved_true).norm() < 5e-3);
  CHECK_FALSE(est.update().updated);  // no scan to register
  constexpr int o = dlivo::imu::ImuExposureState::offset<dlivo::imu::InverseExposure>();
  auto tau_model = [&](const dlivo::imu::ImuExposureState& x, auto& eq) {
    eq.add(o, Eigen::Matrix<double, 1, 1>::Ones(), x.get<dlivo::imu::InverseExposure>()[0] - 1.2,
           1e4);
  };
  CHECK(est.update_with(3, 1, tau_model).updated);
  CHECK(est.exposure() > 1.1);
}
