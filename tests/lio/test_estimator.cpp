// The LIO estimator end to end: a generated walk through the box room (IMU noise and biases,
// range noise, motion distortion) and, when present, the shared 3 s office sequence.
#include <doctest/doctest.h>
#include <dlivo/io/csv.hpp>
#include <dlivo/io/labels.hpp>
#include <dlivo/io/pcd.hpp>
#include <dlivo/io/tum.hpp>
#include <dlivo/lio/estimator.hpp>
#include <dlivo/sim/generator.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "lidar/alloc_counter.hpp"
#include "lidar/box_scene.hpp"

namespace {

/// ATE RMSE after SE(3) (no scale) Umeyama alignment of estimate onto truth, as evo_ape -a.
double ate_rmse(const std::vector<Eigen::Vector3d>& est, const std::vector<Eigen::Vector3d>& gt) {
  REQUIRE(est.size() == gt.size());
  REQUIRE(est.size() >= 3);
  Eigen::Matrix3Xd a(3, est.size()), b(3, gt.size());
  for (std::size_t i = 0; i < est.size(); ++i) {
    a.col(static_cast<Eigen::Index>(i)) = est[i];
    b.col(static_cast<Eigen::Index>(i)) = gt[i];
  }
  const Eigen::Matrix4d T = Eigen::umeyama(a, b, false);
  double sum = 0.0;
  for (std::size_t i = 0; i < est.size(); ++i)
    sum += ((T.topLeftCorner<3, 3>() * est[i] + T.topRightCorner<3, 1>()) - gt[i]).squaredNorm();
  return std::sqrt(sum / static_cast<double>(est.size()));
}

Eigen::Isometry3d test_extrinsic() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() =
      Eigen::AngleAxisd(0.02, Eigen::Vector3d(0.2, 1, -0.4).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.04, 0.01, 0.08);
  return T;
}

struct RunStats {
  double ate = 0;
  int scans = 0, updated = 0;
  dlivo::lio::EstimatorHealth health;
  std::size_t first_map_points = 0, map_points = 0;  ///< after the first scan, at the end
};

/// Runs the estimator over the box-room walk: `seconds` long, starting at rest; every point
/// after the first scan enters the update as `use` (a lio::PointUse).
RunStats run_box_walk(double seconds, int dropout_first = -1, int dropout_last = -1,
                      std::uint8_t use = dlivo::lio::kRegisterAndMap) {
  dlivo::test::BoxScene scene;
  dlivo::test::WalkTrajectory traj;
  traj.rest = 0.4;
  traj.ramp = 0.8;
  dlivo::test::SpinningLidar lidar;
  lidar.range_noise = 0.01;
  dlivo::Calibration calib;
  calib.lidar.T_imu_lidar = test_extrinsic();
  calib.imu.gyro_noise = 1e-3;
  calib.imu.accel_noise = 1e-2;
  const Eigen::Vector3d bg(0.003, -0.002, 0.001), ba(0.03, -0.02, 0.04);
  const auto imu = dlivo::test::synth_imu(traj, 0.0, seconds + 0.05, 200.0, calib.imu.gyro_noise,
                                          calib.imu.accel_noise, bg, ba, 7);
  dlivo::lio::Estimator est(calib);
  dlivo::lio::Prediction pred;
  std::vector<Eigen::Vector3d> e, g;
  std::size_t next_imu = 0;
  RunStats st;
  const int n_scans = static_cast<int>(seconds / lidar.period);
  for (int k = 0; k < n_scans; ++k) {
    const double t0 = k * lidar.period;
    const auto s = dlivo::test::render_scan(scene, traj, lidar, calib.lidar.T_imu_lidar, t0,
                                            100 + static_cast<std::uint64_t>(k));
    // IMU up to a little past the scan end, as a driver delivers it
    while (next_imu < imu.size() && imu[next_imu].stamp_ns <= s.scan.end_ns + 5'000'000)
      est.add_imu(imu[next_imu++]);
    if (k >= dropout_first && k <= dropout_last) continue;  // LiDAR lost
    if (!est.predict(s.scan, pred)) continue;
    ++st.scans;
    const std::vector<std::uint8_t> mask(est.map().empty() ? 0 : s.scan.points.size(), use);
    const auto r = est.update(mask);
    st.updated += r.updated;
    if (!r.map_initialised) est.insert_update_points();
    if (r.map_initialised) st.first_map_points = est.map().num_points();
    e.push_back(est.pose().translation());
    g.push_back(traj.position(t0 + lidar.period));
  }
  st.ate = ate_rmse(e, g);
  st.health = est.health();
  st.map_points = est.map().num_points();
  return st;
}

}  // namespace

TEST_CASE("the estimator tracks a generated walk through a room within a few centimetres") {
  const RunStats st = run_box_walk(6.0);
  MESSAGE("box walk 6 s: ATE RMSE " << st.ate * 100 << " cm over " << st.scans << " scans, "
                                    << st.updated << " updates");
  CHECK(st.scans >= 59);
  CHECK(st.updated >= st.scans - 1);  // all but the first (which builds the map)
  // range noise 1 cm, ~1500 residuals per scan: a working filter stays at millimetres to a
  // centimetre; a broken Jacobian or sign diverges by metres within seconds
  CHECK(st.ate < 0.02);
  CHECK(st.health.static_start);
  CHECK(st.health.imu_gaps == 0);
}

TEST_CASE("points marked register-only correct the pose but never enter the map") {
  const RunStats mapped = run_box_walk(3.0);
  const RunStats only = run_box_walk(3.0, -1, -1, dlivo::lio::kRegisterOnly);
  const RunStats none = run_box_walk(3.0, -1, -1, dlivo::lio::kUnused);
  MESSAGE("box walk 3 s: ATE " << mapped.ate * 100 << " cm mapped, " << only.ate * 100
                               << " cm register-only; map points " << mapped.map_points << " vs "
                               << only.map_points);
  CHECK(mapped.map_points > mapped.first_map_points);
  CHECK(only.first_map_points > 0);
  CHECK(only.map_points == only.first_map_points);  // the first scan's map, nothing added
  CHECK(only.updated >= only.scans - 1);
  CHECK(only.ate < 0.02);
  CHECK(none.updated == 0);  // unused points give no residual
  CHECK(none.map_points == none.first_map_points);
}

TEST_CASE("a LiDAR dropout is bridged on IMU only and tracking resumes") {
  const RunStats st = run_box_walk(5.0, 20, 24);  // 0.5 s without scans
  MESSAGE("box walk with 0.5 s dropout: ATE RMSE " << st.ate * 100 << " cm");
  CHECK(st.ate < 0.05);
  CHECK(st.updated >= st.scans - 2);
}

namespace {

/// The 16 numbers of `key: [...]` in a calib.yaml, row-major (a stdlib-only stand-in for
/// io/calib_yaml.hpp, which needs yaml-cpp that this suite does not link).
Eigen::Isometry3d yaml_matrix(const std::filesystem::path& path, const std::string& key) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    const auto at = line.find(key + ":");
    if (at == std::string::npos) continue;
    std::string list = line.substr(line.find('[') + 1);
    list = list.substr(0, list.find(']'));
    for (char& c : list) c = c == ',' ? ' ' : c;
    std::istringstream ss(list);
    Eigen::Matrix4d M;
    for (int i = 0; i < 16; ++i) ss >> M(i / 4, i % 4);
    Eigen::Isometry3d T;
    T.matrix() = M;
    return T;
  }
  FAIL("no " << key << " in " << path);
  return Eigen::Isometry3d::Identity();
}

struct SharedRun {
  double ate = 0;
  int scans = 0, updated = 0;
};

/// Runs the shared sequence; with `gt_labels`, only ground-truth static points are used (a
/// perfect dynamic detector), else every point (the --no-dynamic baseline).
SharedRun run_shared(const std::filesystem::path& dir, bool gt_labels) {
  dlivo::Calibration calib;
  calib.lidar.T_imu_lidar = yaml_matrix(dir / "calib.yaml", "T_imu_lidar");
  const auto imu = dlivo::io::read_imu_csv(dir / "imu0" / "data.csv");
  const auto index = dlivo::io::read_file_index(dir / "lidar0" / "data.csv");
  const auto gt = dlivo::io::read_tum(dir / "gt" / "trajectory.tum");
  dlivo::lio::Estimator est(calib);
  dlivo::lio::Prediction pred;
  std::size_t next_imu = 0;
  std::vector<Eigen::Vector3d> e, g;
  SharedRun run;
  for (const auto& entry : index) {
    const dlivo::TimeNs end = entry.stamp_ns + 100'000'000;
    const auto scan =
        dlivo::io::read_pcd_scan(dir / "lidar0" / "data" / entry.filename, entry.stamp_ns, end);
    while (next_imu < imu.size() && imu[next_imu].stamp_ns <= end + 5'000'000)
      est.add_imu(imu[next_imu++]);
    if (!est.predict(scan, pred)) continue;
    std::vector<std::uint8_t> mask;
    if (gt_labels) {
      mask =
          dlivo::io::read_labels(dir / "gt" / "labels" / (std::to_string(entry.stamp_ns) + ".bin"));
      REQUIRE(mask.size() == scan.points.size());
      for (auto& m : mask) m = m == 0 ? 1 : 0;  // label 0 = static
    }
    const auto r = est.update(mask);
    run.updated += r.updated;
    ++run.scans;
    if (!r.map_initialised) est.insert_update_points();
    const auto it = std::find_if(gt.begin(), gt.end(), [&](const dlivo::StampedPose& p) {
      return std::llabs(p.stamp_ns - end) < 1'000'000;
    });
    if (it == gt.end()) continue;
    e.push_back(est.pose().translation());
    g.push_back(it->p);
  }
  run.ate = ate_rmse(e, g);
  return run;
}

}  // namespace

TEST_CASE("the estimator on the shared 3 s office walk stays within centimetres") {
  const std::filesystem::path dir =
      std::filesystem::path(DLIVO_SHARED_DATA_DIR) / "sim_office_walk";
  if (!std::filesystem::exists(dir / "gt" / "trajectory.tum")) {
    MESSAGE("shared data not found (" << dir.string() << "): skipped");
    return;
  }
  const SharedRun clean = run_shared(dir, true);
  const SharedRun all = run_shared(dir, false);
  MESSAGE("sim_office_walk: ATE RMSE " << clean.ate * 100 << " cm with ground-truth static points, "
                                       << all.ate * 100 << " cm with every point, over "
                                       << clean.scans << " scans");
  CHECK(clean.scans >= 29);
  CHECK(clean.updated >= clean.scans - 1);
  CHECK(clean.ate < 0.03);
  CHECK(all.ate < 0.10);
}

namespace {

/// A small fixed rig for the robustness cases: static room scans and IMU at rest.
struct StaticRig {
  dlivo::test::BoxScene scene;
  dlivo::test::WalkTrajectory traj;  // rest = 1e9: never moves
  dlivo::test::SpinningLidar lidar;
  dlivo::Calibration calib;
  std::vector<dlivo::ImuSample> imu;
  StaticRig() {
    traj.rest = 1e9;
    traj.ramp = 1.0;
    lidar.columns = 256;
    imu = dlivo::test::synth_imu(traj, 0.0, 5.0, 200.0, 1e-3, 1e-2, Eigen::Vector3d::Zero(),
                                 Eigen::Vector3d::Zero(), 3);
  }
  dlivo::LidarScan scan(int k) const {
    return dlivo::test::render_scan(scene, traj, lidar, Eigen::Isometry3d::Identity(), 0.1 * k,
                                    static_cast<std::uint64_t>(k + 1))
        .scan;
  }
  void feed(dlivo::lio::Estimator& est, std::size_t& next, dlivo::TimeNs until) const {
    while (next < imu.size() && imu[next].stamp_ns <= until) est.add_imu(imu[next++]);
  }
};

}  // namespace

TEST_CASE("the first map waits for a scan of which enough points may enter the map") {
  StaticRig rig;
  dlivo::lio::Estimator est(rig.calib);
  dlivo::lio::Prediction pred;
  std::size_t next = 0;
  // Every 40th point static (2.5 %), the rest undecided: no map yet, and neither the update's
  // points nor a few late static points start one.
  rig.feed(est, next, dlivo::s_to_ns(0.2));
  const auto s1 = rig.scan(1);
  REQUIRE(est.predict(s1, pred));
  std::vector<std::uint8_t> mask(s1.points.size(), dlivo::lio::kRegisterOnly);
  for (std::size_t i = 0; i < mask.size(); i += 40) mask[i] = dlivo::lio::kRegisterAndMap;
  CHECK_FALSE(est.update(mask).map_initialised);
  est.insert_update_points();
  est.insert(std::vector<Eigen::Vector3f>(50, Eigen::Vector3f(2.0f, 0.0f, 0.0f)));
  CHECK(est.map().empty());
  // Half the points static: this scan is the map.
  rig.feed(est, next, dlivo::s_to_ns(0.3));
  const auto s2 = rig.scan(2);
  REQUIRE(est.predict(s2, pred));
  mask.assign(s2.points.size(), dlivo::lio::kRegisterOnly);
  for (std::size_t i = 0; i < mask.size(); i += 2) mask[i] = dlivo::lio::kRegisterAndMap;
  CHECK(est.update(mask).map_initialised);
  CHECK_FALSE(est.map().empty());
  // A share of 0 restores "any static point starts the map".
  dlivo::lio::EstimatorSettings any;
  any.min_first_map_share = 0.0;
  dlivo::lio::Estimator eager(rig.calib, any);
  next = 0;
  rig.feed(eager, next, dlivo::s_to_ns(0.2));
  REQUIRE(eager.predict(s1, pred));
  mask.assign(s1.points.size(), dlivo::lio::kRegisterOnly);
  for (std::size_t i = 0; i < mask.size(); i += 40) mask[i] = dlivo::lio::kRegisterAndMap;
  CHECK(eager.update(mask).map_initialised);
}

TEST_CASE("the estimator waits for the IMU, survives empty and tiny scans and reports IMU gaps") {
  StaticRig rig;
  dlivo::lio::Estimator est(rig.calib);
  dlivo::lio::Prediction pred;
  std::size_t next = 0;
  // no IMU yet: not initialised
  CHECK_FALSE(est.predict(rig.scan(0), pred));
  CHECK_FALSE(est.initialised());
  CHECK_FALSE(est.update().updated);

  // an empty first scan after initialisation: predicted, but it cannot build the map
  rig.feed(est, next, dlivo::s_to_ns(0.2));
  dlivo::LidarScan empty;
  empty.start_ns = dlivo::s_to_ns(0.1);
  empty.end_ns = dlivo::s_to_ns(0.2);
  REQUIRE(est.predict(empty, pred));
  CHECK(pred.points.empty());
  CHECK_FALSE(est.update().map_initialised);
  CHECK(est.map().empty());

  // the next full scan builds the map; a later one updates
  rig.feed(est, next, dlivo::s_to_ns(0.3));
  REQUIRE(est.predict(rig.scan(2), pred));
  CHECK(est.update().map_initialised);
  rig.feed(est, next, dlivo::s_to_ns(0.4));
  REQUIRE(est.predict(rig.scan(3), pred));
  const auto good = est.update();
  CHECK(good.updated);
  CHECK(good.residuals > 500);

  // a scan of 5 points cannot constrain the pose: propagated only, and counted
  rig.feed(est, next, dlivo::s_to_ns(0.5));
  auto tiny = rig.scan(4);
  tiny.points.resize(5);
  REQUIRE(est.predict(tiny, pred));
  CHECK_FALSE(est.update().updated);
  CHECK(est.health().skipped_updates == 1);

  // a mask that selects nothing: no update either
  rig.feed(est, next, dlivo::s_to_ns(0.6));
  const auto s5 = rig.scan(5);
  REQUIRE(est.predict(s5, pred));
  CHECK_FALSE(est.update(std::vector<std::uint8_t>(s5.points.size(), 0)).updated);

  // a 0.3 s IMU gap: reported, bridged, and the pose is still right afterwards
  while (next < rig.imu.size() && rig.imu[next].stamp_ns <= dlivo::s_to_ns(0.7))
    est.add_imu(rig.imu[next++]);
  while (next < rig.imu.size() && rig.imu[next].stamp_ns < dlivo::s_to_ns(1.0)) ++next;  // lost
  rig.feed(est, next, dlivo::s_to_ns(1.1));
  REQUIRE(est.predict(rig.scan(10), pred));
  CHECK(est.update().updated);
  CHECK(est.health().imu_gaps == 1);
  CHECK(est.health().longest_imu_gap == doctest::Approx(0.3).epsilon(0.05));
  // duplicated and out-of-order samples are rejected, not fatal
  est.add_imu(rig.imu[next - 1]);
  est.add_imu(rig.imu[next - 5]);
  CHECK(est.health().imu_rejected == 2);
  CHECK(est.pose().translation().norm() < 0.01);  // the rig never moved
  CHECK(est.health().static_start);
}

TEST_CASE("a warm estimator allocates nothing per scan") {
  StaticRig rig;
  dlivo::lio::Estimator est(rig.calib);
  dlivo::lio::Prediction pred;
  std::size_t next = 0;
  std::vector<dlivo::LidarScan> scans;
  for (int k = 0; k < 24; ++k) scans.push_back(rig.scan(k));
  auto step = [&](int k) {
    rig.feed(est, next, scans[static_cast<std::size_t>(k)].end_ns + 5'000'000);
    REQUIRE(est.predict(scans[static_cast<std::size_t>(k)], pred));
    const auto r = est.update();
    if (!r.map_initialised) est.insert_update_points();
  };
  // warm: the buffers grow to the scan size and the map to the room within a few scans
  for (int k = 0; k < 16; ++k) step(k);
  dlivo::test::AllocationCounter counter;
  for (int k = 16; k < 24; ++k) step(k);
  CHECK(counter.count() == 0);
}

TEST_CASE("the estimator on short generated sequences of the project's simulator") {
  // 4 s of each rig: the walk starts after ~0.5 s of rest; every point is used (no detector),
  // so pedestrians and cars are in the scans and must be gated out by the residual tests.
  struct Case {
    const char* scene;
    const char* lidar;
    const char* motion;
    double bound;  ///< [m]: measured 2-14 mm (docs/lio.md); a broken filter drifts metres
  };
  for (const Case c :
       {Case{"office", "os1-32", "walk", 0.02}, Case{"street", "mid360", "drive", 0.03},
        Case{"office", "avia", "walk", 0.03}}) {
    dlivo::sim::SequenceSpec spec;
    spec.scene = c.scene;
    spec.lidar = c.lidar;
    spec.motion = c.motion;
    spec.seconds = 4.0;
    spec.camera = false;
    spec.seed = 5;
    dlivo::sim::Generator gen(spec);
    dlivo::lio::Estimator est(gen.calibration());
    dlivo::lio::Prediction pred;
    dlivo::sim::SimScan sim;
    const auto& imu = gen.imu().noisy;
    std::size_t next = 0;
    std::vector<Eigen::Vector3d> e, g;
    for (int k = 0; k < gen.scan_count(); ++k) {
      gen.scan(k, sim);
      while (next < imu.size() && imu[next].stamp_ns <= sim.scan.end_ns + 5'000'000)
        est.add_imu(imu[next++]);
      if (!est.predict(sim.scan, pred)) continue;
      if (!est.update().map_initialised) est.insert_update_points();
      e.push_back(est.pose().translation());
      g.push_back(gen.pose_at(sim.scan.end_ns).p);
    }
    const double ate = ate_rmse(e, g);
    const std::string name = std::string(c.scene) + "/" + c.lidar + "/" + c.motion;
    MESSAGE(name << " 4 s: ATE RMSE " << ate * 100 << " cm");
    CHECK(e.size() >= 39);
    CHECK(ate < c.bound);
  }
}
