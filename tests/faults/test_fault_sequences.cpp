// The pipeline under sensor faults, one generated OS1-32 office walk per fault: it must not
// crash, must name the fault in its warnings, and must keep the trajectory error bounded.
// Each bound is about 3x the value measured when the test was written (in the comment), so a
// regression fails while the deterministic run passes with margin.
#include <doctest/doctest.h>

#include "fault_run.hpp"

using fault_test::FaultRun;
using fault_test::run_faulty;
using fault_test::short_spec;
using fault_test::warns;

namespace {
void report(const std::string& name, const FaultRun& r) {
  MESSAGE(name << ": " << r.frames << " frames, " << r.posed << " posed, ATE " << r.ate
               << " m (max " << r.max_error << " m), restarts " << r.restarts << ", images "
               << r.images_used << ", gap poses " << r.gap_poses << " (max error "
               << r.gap_max_error << " m), inconsistent scans "
               << r.health.estimator.inconsistent_scans << ", peak true dynamic share "
               << r.peak_true_dynamic_share << fault_test::joined(r.warnings));
}
}  // namespace

TEST_CASE("faults: the fault-free baseline warns of nothing") {
  const FaultRun r = run_faulty(short_spec(6.0), {});
  report("baseline", r);
  CHECK(r.warnings.empty());
  CHECK(r.restarts == 0);
  CHECK(r.ate < 0.0046);  // measured 0.0015 m
}

TEST_CASE("faults: a 2 s LiDAR dropout is carried on the IMU") {
  dlivo::sim::FaultSpec f;
  f.lidar_dropout = {3.0, 5.0};
  const FaultRun r = run_faulty(short_spec(7.0), f);
  report("lidar dropout", r);
  CHECK(warns(r, "LiDAR dropout"));
  CHECK(r.health.estimator.longest_lidar_gap == doctest::Approx(2.0).epsilon(0.06));
  CHECK(r.ate < 0.0052);  // measured 0.0017 m (max error 0.0035 m)
}

// The same dropout with the camera on: each image of the gap is a camera-only frame, its pose
// in the trajectory; the VIO corrects the IMU prediction from the visual map.
TEST_CASE("faults: a 2 s LiDAR dropout is carried by the IMU and the camera") {
  dlivo::sim::FaultSpec f;
  f.lidar_dropout = {3.0, 5.0};
  const FaultRun r = run_faulty(short_spec(7.0, true), f);
  report("lidar dropout, camera", r);
  const FaultRun imu_only =
      run_faulty(short_spec(7.0, true), f,
                 [](dlivo::pipeline::PipelineSettings& s) { s.vio_in_dropouts = false; });
  report("lidar dropout, camera, no VIO in the gap", imu_only);
  CHECK(warns(r, "LiDAR dropout"));
  CHECK(warns(r, "the camera updated the state"));
  CHECK(r.health.camera_only_frames >= 19);  // an image every 0.1 s through the 2 s gap
  CHECK(r.gap_poses == static_cast<std::size_t>(r.health.camera_only_frames));
  CHECK(r.health.camera_only_updates >= r.health.camera_only_frames / 2);
  CHECK(imu_only.health.camera_only_updates == 0);
  // Measured: the gap poses' largest error 0.0067 m with the VIO, 0.0153 m on the IMU alone.
  CHECK(r.gap_max_error < imu_only.gap_max_error);
  CHECK(r.gap_max_error < 0.02);
  CHECK(r.ate < 0.0085);  // measured 0.0028 m over scan and gap poses (0.0035 m IMU only)
}

TEST_CASE("faults: a 0.5 s IMU gap") {
  dlivo::sim::FaultSpec f;
  f.imu_gap = {3.0, 3.5};
  const FaultRun r = run_faulty(short_spec(6.0), f);
  report("imu gap", r);
  CHECK(warns(r, "IMU gap"));
  CHECK(r.health.estimator.longest_imu_gap == doctest::Approx(0.5).epsilon(0.02));
  CHECK(r.ate < 0.062);  // measured 0.0206 m (max error 0.087 m)
}

TEST_CASE("faults: duplicated and out-of-order IMU and scan stamps") {
  dlivo::sim::FaultSpec f;
  f.imu_disorder = {2.5, 4.5};
  f.scan_disorder = {2.5, 4.5};
  const FaultRun r = run_faulty(short_spec(6.0), f);
  report("disorder", r);
  CHECK(warns(r, "IMU samples rejected"));
  CHECK(warns(r, "scans rejected"));
  CHECK(r.ate < 0.005);  // measured 0.0017 m
}

TEST_CASE("faults: empty scans") {
  dlivo::sim::FaultSpec f;
  f.empty_scans = {3.0, 3.5};
  const FaultRun r = run_faulty(short_spec(6.0), f);
  report("empty scans", r);
  CHECK(warns(r, "empty scans"));
  CHECK(r.health.estimator.empty_scans == 5);
  CHECK(r.ate < 0.0051);  // measured 0.0017 m
}

TEST_CASE("faults: NaN and Inf points") {
  dlivo::sim::FaultSpec f;
  f.bad_points = {2.5, 4.5};
  const FaultRun r = run_faulty(short_spec(6.0), f);
  report("nan points", r);
  CHECK(warns(r, "non-finite"));
  CHECK(r.ate < 0.0047);  // measured 0.0015 m
}

// dlivo_sim --crowd: pedestrians crossing close in front; with the OS1-32's 360 degrees they
// cover up to 26 % of a scan's points (generator truth; 8 % in the plain walk).
TEST_CASE("faults: movers crowd the view (dlivo_sim --crowd)") {
  dlivo::sim::SequenceSpec spec = short_spec(6.0);
  spec.crowd = true;
  const FaultRun r = run_faulty(spec, {});
  report("crowd", r);
  CHECK(r.peak_true_dynamic_share > 0.2);  // the scenario is the crowded one (0.26)
  CHECK(warns(r, "crowded scans"));
  CHECK(r.ate < 0.0049);  // measured 0.0016 m
}

// dlivo_sim --dense-crowd: a one-way stream of pedestrians all around the sensor, most of every
// scan's points (generator truth: up to 63 %).
TEST_CASE("faults: movers cover most of the view (dlivo_sim --dense-crowd)") {
  dlivo::sim::SequenceSpec spec = short_spec(6.0);
  spec.dense_crowd = true;
  const FaultRun r = run_faulty(spec, {});
  report("dense crowd", r);
  CHECK(r.peak_true_dynamic_share > 0.5);  // the scenario is the dense one
  CHECK(warns(r, "crowded scans"));
  CHECK(r.restarts == 0);
  CHECK(r.ate < 0.0087);  // measured 0.0029 m (max error 0.0058 m)
}

TEST_CASE("faults: a long rest after walking") {
  dlivo::sim::SequenceSpec spec = short_spec(12.0);
  spec.motion = "walk-rest";
  const FaultRun r = run_faulty(spec, {});
  report("rest", r);
  CHECK(warns(r, "at rest"));
  CHECK(r.ate < 0.004);  // measured 0.0013 m
}

TEST_CASE("faults: a sudden fast rotation") {
  dlivo::sim::SequenceSpec spec = short_spec(6.0);
  spec.motion = "walk-spin";
  const FaultRun r = run_faulty(spec, {});
  report("spin", r);
  CHECK(warns(r, "fast rotation"));
  CHECK(r.ate < 0.0043);  // measured 0.0014 m
}

TEST_CASE("faults: a camera that stops") {
  dlivo::sim::FaultSpec f;
  f.camera_stop = 3.0;
  const FaultRun r = run_faulty(short_spec(5.0, true), f);
  report("camera stop", r);
  CHECK(warns(r, "camera gap"));
  CHECK(r.ate < 0.0045);  // measured 0.0015 m
}
