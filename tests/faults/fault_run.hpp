// Runs the real pipeline over a generated sequence with injected sensor faults (sim/faults.hpp)
// and scores the trajectory against the generator's truth: shared by the fault test files.
#pragma once

#include <doctest/doctest.h>

#include <algorithm>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <dlivo/eval/ate.hpp>
#include <dlivo/pipeline.hpp>
#include <dlivo/sim/faults.hpp>
#include <dlivo/sim/generator.hpp>

namespace fault_test {

struct FaultRun {
  std::size_t frames = 0, posed = 0, restarts = 0;
  double ate = 0.0;        ///< ATE RMSE after SE(3) alignment [m]
  double max_error = 0.0;  ///< largest aligned position error [m]
  dlivo::pipeline::PipelineHealth health;
  std::vector<std::string> warnings;
  std::size_t images_used = 0;
  std::size_t gap_poses = 0;   ///< poses of camera-only frames (images in a LiDAR dropout)
  double gap_max_error = 0.0;  ///< their largest aligned position error [m]
  double peak_true_dynamic_share = 0.0;  ///< largest share of mover points in one scan (truth)
};

/// A short OS1-32 office sequence without camera unless asked: the suite stays fast.
inline dlivo::sim::SequenceSpec short_spec(double seconds, bool camera = false) {
  dlivo::sim::SequenceSpec spec;
  spec.scene = "office";
  spec.lidar = "os1-32";
  spec.motion = "walk";
  spec.seconds = seconds;
  spec.camera = camera;
  spec.seed = 3;
  return spec;
}

/// `tune` edits the sensor's default settings (ablations).
template <class Tune = void (*)(dlivo::pipeline::PipelineSettings&)>
FaultRun run_faulty(
    const dlivo::sim::SequenceSpec& spec, const dlivo::sim::FaultSpec& f,
    Tune&& tune = [](dlivo::pipeline::PipelineSettings&) {}) {
  dlivo::sim::Generator gen(spec);
  dlivo::pipeline::PipelineSettings settings =
      dlivo::pipeline::default_settings_for(gen.calibration());
  tune(settings);
  dlivo::pipeline::Pipeline<> pipeline(gen.calibration(), settings);
  const std::vector<dlivo::ImuSample> imu = dlivo::sim::faulty_imu(gen.imu().noisy, spec.t0_ns, f);
  std::size_t next_imu = 0;
  int next_image = 0;  // the camera keeps running through a LiDAR dropout: images of every scan
  dlivo::sim::SimScan scan;
  dlivo::Image image;
  std::vector<dlivo::StampedPose> est, truth;
  std::vector<bool> in_gap;
  FaultRun run;
  auto keep_gap_poses = [&](const dlivo::pipeline::FrameResult& frame) {
    for (const dlivo::StampedPose& p : frame.gap_poses) {
      est.push_back(p);
      truth.push_back(gen.pose_at(p.stamp_ns));
      in_gap.push_back(true);
      ++run.gap_poses;
    }
  };
  for (const int k : dlivo::sim::faulty_scan_order(gen, f)) {
    gen.scan(k, scan);
    dlivo::sim::corrupt_scan(f, gen.seconds_of(scan.scan.start_ns), scan);
    // The images of every scan up to this one (the camera runs through a LiDAR dropout),
    // merged with the IMU by stamp as a driver feeds them.
    dlivo::pipeline::feed_by_stamp(
        [&]() -> std::optional<dlivo::TimeNs> {
          if (next_imu >= imu.size()) return std::nullopt;
          return dlivo::pipeline::due(imu[next_imu].stamp_ns, scan.scan.end_ns);
        },
        [&]() -> std::optional<dlivo::TimeNs> {
          if (gen.has_camera() && next_image <= k) return gen.scan_end_ns(next_image);
          return std::nullopt;
        },
        [&] { pipeline.add_imu(imu[next_imu++]); },
        [&] {
          if (dlivo::sim::keeps_image(f, gen.seconds_of(gen.scan_end_ns(next_image)))) {
            gen.image(next_image, image);
            pipeline.add_image(image);
          }
          ++next_image;
        });
    const dlivo::pipeline::FrameResult& frame = pipeline.process(scan.scan);
    ++run.frames;
    if (!scan.labels.empty()) {
      std::size_t movers = 0;
      for (const std::uint8_t l : scan.labels) movers += l;
      run.peak_true_dynamic_share =
          std::max(run.peak_true_dynamic_share,
                   static_cast<double>(movers) / static_cast<double>(scan.labels.size()));
    }
    REQUIRE(frame.labels.size() == scan.scan.points.size());
    if (frame.restarted) ++run.restarts;
    if (frame.camera.has_image) ++run.images_used;
    keep_gap_poses(frame);
    if (!frame.has_pose) continue;
    REQUIRE(frame.pose.p.allFinite());
    ++run.posed;
    est.push_back(frame.pose);
    truth.push_back(gen.pose_at(frame.end_ns));
    in_gap.push_back(false);
  }
  keep_gap_poses(pipeline.finish());  // a dropout at the end leaves its frames to finish()
  run.health = pipeline.health();
  run.warnings = dlivo::pipeline::health_warnings(run.health);
  if (est.size() >= 3) {
    const dlivo::eval::AteResult ate = dlivo::eval::compute_ate(truth, est);
    run.ate = ate.stats.rmse;
    run.max_error = ate.stats.max;
    for (std::size_t i = 0; i < ate.errors.size(); ++i)
      if (in_gap[ate.pairs.est[i]]) run.gap_max_error = std::max(run.gap_max_error, ate.errors[i]);
  }
  return run;
}

/// True when one warning line contains `word`.
inline bool warns(const FaultRun& r, const std::string& word) {
  return std::any_of(r.warnings.begin(), r.warnings.end(),
                     [&](const std::string& w) { return w.find(word) != std::string::npos; });
}

inline std::string joined(const std::vector<std::string>& w) {
  std::string s;
  for (const auto& x : w) s += "\n  " + x;
  return s;
}

}  // namespace fault_test
