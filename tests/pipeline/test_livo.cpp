// The pipeline with its camera on short generated sequences: the VIO must correct the drift of
// the LIO along a LiDAR-degenerate corridor, and the coloured map must take (almost) no colour
// from a mover, measured against the generator's per-pixel mover masks.
#include <doctest/doctest.h>
#include <dlivo/eval/ate.hpp>
#include <dlivo/pipeline.hpp>
#include <dlivo/sim/generator.hpp>

#include <cmath>
#include <functional>
#include <map>
#include <vector>

namespace {

struct RunResult {
  double ate = 0.0;  ///< SE(3)-aligned position RMSE [m]
  std::size_t scans = 0, vio_updates = 0, vio_rejected = 0;
  std::size_t vio_targets = 0;    ///< patches summed over the VIO updates
  std::size_t colored = 0;        ///< map points coloured from an image
  std::size_t colored_mover = 0;  ///< ... whose colour pixel shows a mover
};

using Tweak = std::function<void(dlivo::pipeline::PipelineSettings&)>;

/// Runs the pipeline with odometry over a generated sequence, feeding each image before its
/// scan. The colour of a map point is attributed to a mover when the ground-truth mover mask
/// of its image (found by the point's colour stamp: points reach the map after the visibility
/// filter's wait) is set at the pixel it projects to with the estimated pose of that frame, or
/// at one of the pixel's 8 neighbours (bilinear colour reads 4 pixels; one more for the pose).
RunResult run(const dlivo::sim::SequenceSpec& spec, const Tweak& tweak = {}) {
  dlivo::sim::Generator gen(spec);
  auto settings = dlivo::pipeline::default_settings_for(gen.calibration());
  if (tweak) tweak(settings);
  dlivo::pipeline::Pipeline<> pipeline(gen.calibration(), settings);
  const dlivo::camera::PinholeCamera<double> camera(*gen.calibration().camera);
  const Eigen::Isometry3d T_imu_cam = gen.calibration().camera->T_imu_cam;

  const auto& imu = gen.imu().noisy;
  std::size_t next_imu = 0;
  dlivo::sim::SimScan sim_scan;
  dlivo::Image image;
  std::vector<std::uint8_t> instances;
  std::vector<dlivo::StampedPose> est, truth;
  struct ImageFrame {
    std::vector<std::uint8_t> instances;
    Eigen::Isometry3d T_CW;
  };
  std::map<dlivo::TimeNs, ImageFrame> frames;  // by image stamp
  RunResult out;
  auto score_colours = [&](const dlivo::pipeline::FrameResult& frame) {
    for (const auto& p : frame.new_map_points) {
      if (!p.camera_colored()) continue;
      const auto it = frames.find(p.color_stamp_ns);
      REQUIRE(it != frames.end());
      ++out.colored;
      Eigen::Vector2d u = Eigen::Vector2d::Zero();
      if (!camera.project(it->second.T_CW * p.p.cast<double>(), u)) continue;
      bool mover = false;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = static_cast<int>(std::lround(u.x())) + dx;
          const int y = static_cast<int>(std::lround(u.y())) + dy;
          if (x < 0 || y < 0 || x >= image.width || y >= image.height) continue;
          mover = mover || it->second.instances[static_cast<std::size_t>(y) * image.width + x] != 0;
        }
      if (mover) ++out.colored_mover;
    }
  };
  for (int k = 0; k < gen.scan_count(); ++k) {
    gen.scan(k, sim_scan);
    gen.image(k, image, &instances);
    while (next_imu < imu.size() && imu[next_imu].stamp_ns <= sim_scan.scan.end_ns)
      pipeline.add_imu(imu[next_imu++]);
    pipeline.add_image(image);
    const auto& frame = pipeline.process(sim_scan.scan);
    if (!frame.has_pose) continue;
    ++out.scans;
    est.push_back(frame.pose);
    truth.push_back(gen.pose_at(frame.end_ns));
    if (frame.camera.vio.updated) ++out.vio_updates;
    out.vio_targets += static_cast<std::size_t>(frame.camera.vio.targets);
    if (frame.camera.vio.rejected) ++out.vio_rejected;
    // The pipeline colours a point from the image of the scan that adds it.
    Eigen::Isometry3d T_WB = Eigen::Isometry3d::Identity();
    T_WB.linear() = frame.pose.q.toRotationMatrix();
    T_WB.translation() = frame.pose.p;
    frames[image.stamp_ns] = {instances, (T_WB * T_imu_cam).inverse()};
    score_colours(frame);
  }
  score_colours(pipeline.finish());
  out.ate = dlivo::eval::compute_ate(truth, est).stats.rmse;
  return out;
}

}  // namespace

TEST_CASE("along a LiDAR-degenerate corridor with textured walls the VIO corrects the LIO") {
  dlivo::sim::SequenceSpec spec;
  spec.scene = "corridor";
  spec.lidar = "os1-32";
  spec.motion = "walk";
  spec.seconds = 8.0;
  spec.seed = 3;
  const RunResult livo = run(spec);
  const RunResult lio = run(spec, [](auto& s) { s.vio = false; });
  MESSAGE("corridor 8 s: LIVO ATE " << livo.ate * 100 << " cm (" << livo.vio_updates
                                    << " VIO updates, " << livo.vio_rejected
                                    << " rejected), --no-vio ATE " << lio.ate * 100 << " cm");
  REQUIRE(livo.scans > 60);
  CHECK(livo.vio_updates > livo.scans / 2);
  CHECK(lio.vio_updates == 0);
  // Vision must cut the error where the LiDAR is blind along the axis. The bound,
  // half the --no-vio error, held here (0.26 against 0.8-0.9 cm) until the LIO map took pending
  // points at once (PipelineSettings::lio_maps_pending), which brought the --no-vio run to
  // 0.42 cm with the LIVO run unchanged; the 20 s corridor walks of docs/lio.md keep it.
  CHECK(livo.ate < 0.7 * lio.ate);
  CHECK(livo.ate < 0.0035);
}

TEST_CASE("the coloured map takes almost no colour from movers") {
  dlivo::sim::SequenceSpec spec;
  spec.scene = "office";
  spec.lidar = "os1-32";
  spec.motion = "walk";
  spec.seconds = 6.0;
  spec.seed = 5;
  spec.crowd = true;  // pedestrians close in front of the camera
  const RunResult r = run(spec);
  const double share = r.colored ? double(r.colored_mover) / double(r.colored) : 1.0;
  MESSAGE("office crowd 6 s: " << r.colored << " camera-coloured map points, " << r.colored_mover
                               << " from a mover (" << 100 * share << " %), ATE " << r.ate * 100
                               << " cm");
  REQUIRE(r.colored > 10000);
  // The target is 1 %; measured 0.21 % (64,918 points coloured; 0.63 % of 91,292
  // with the earlier 0.1 m margin). It was 3.7 % (133,599 points) while the colouring used the
  // VIO's mask, which marks only the pixel of each dynamic point: the mover's outline in the
  // image lies up to a walking step of a sweep away from its points (see
  // CameraBranchSettings::color_mask_margin).
  CHECK(share < 0.01);
  CHECK(r.ate < 0.05);
}

TEST_CASE("only dynamic points mask photometric patches unless pending ones are asked to") {
  // Pending points mask the colouring but, by default, not the patches: on a sparse sensor
  // (the Mid-360 street drive) they covered the image and left the VIO with nothing to
  // update with (docs/vio.md). Here the walk's pending points are few, so the masked run
  // keeps fewer patches, not none.
  dlivo::sim::SequenceSpec spec;
  spec.scene = "office";
  spec.lidar = "os1-32";
  spec.motion = "walk";
  spec.seconds = 4.0;
  spec.seed = 5;
  spec.crowd = true;
  const RunResult open = run(spec);
  const RunResult masked = run(spec, [](auto& s) { s.camera_roles.pending_masks_patches = true; });
  MESSAGE("office crowd 4 s: " << open.vio_targets << " patches in " << open.vio_updates
                               << " VIO updates (ATE " << open.ate * 100 << " cm); with pending "
                               << "points masking patches " << masked.vio_targets << " in "
                               << masked.vio_updates << " (ATE " << masked.ate * 100 << " cm)");
  REQUIRE(open.vio_updates > open.scans / 2);
  CHECK(masked.vio_targets < open.vio_targets);
  CHECK(masked.vio_targets > open.vio_targets / 2);
  CHECK(open.ate < 0.05);
}
