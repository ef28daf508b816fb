// The sequence generator: a SequenceSpec fully determines a synthetic run (scans with labels,
// IMU, images, ground truth); scans and images are produced one at a time, in any order.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <dlivo/core/calibration.hpp>
#include <dlivo/core/ensure.hpp>
#include <dlivo/core/time.hpp>
#include <dlivo/core/types.hpp>
#include <dlivo/sim/camera_render.hpp>
#include <dlivo/sim/imu_synthesis.hpp>
#include <dlivo/sim/lidar_pattern.hpp>
#include <dlivo/sim/random.hpp>
#include <dlivo/sim/scenes.hpp>
#include <dlivo/sim/trajectory.hpp>

namespace dlivo::sim {

struct SequenceSpec {
  std::string scene = "office";    ///< office, corridor, poster_wall, street
  std::string lidar = "os1-32";    ///< os1-32, avia, mid360
  std::string motion = "walk";     ///< fixed, walk, drive (street only), walk-rest, walk-spin
  double seconds = 10.0;           ///< duration [s]; scans = floor(seconds * 10)
  std::uint64_t seed = 1;          ///< random seed of movers, noise and textures
  bool movers = true;              ///< pedestrians (and cars in the street)
  bool camera = true;              ///< render a 640 x 480 RGB frame at every scan end
  bool crowd = false;              ///< extra pedestrians crossing close in front of the sensor
  bool dense_crowd = false;        ///< a one-way stream of pedestrians around the sensor
  bool camera_distortion = false;  ///< radial-tangential lens (else an ideal pinhole)
  bool imu_noise = true;           ///< false: the noisy IMU equals the clean one
  TimeNs t0_ns = 1'700'000'000'000'000'000;  ///< stamp of the sequence start [ns]
};

/// One simulated scan with its ground truth, point for point.
struct SimScan {
  LidarScan scan;                            ///< noisy points, LiDAR frame, acquisition order
  std::vector<std::uint8_t> labels;          ///< 0 static, 1 dynamic
  std::vector<std::uint8_t> instances;       ///< 0 static, else mover index + 1 (saturates at 255)
  std::vector<Eigen::Vector3f> world_clean;  ///< noiseless hit in W at the point's own time
};

/// The rig of the simulator: fixed extrinsics with small misalignments, as a real rig has.
inline Calibration sim_calibration(const SequenceSpec& spec, const LidarPattern& pattern) {
  Calibration c;
  const double deg = 3.14159265358979323846 / 180.0;
  const LidarPatternSettings& ls = pattern.settings();
  c.lidar.model = ls.model;
  c.lidar.rate_hz = ls.rate_hz;
  c.lidar.min_range = ls.min_range;
  c.lidar.max_range = ls.max_range;
  c.lidar.T_imu_lidar.linear() = (Eigen::AngleAxisd(1.5 * deg, Eigen::Vector3d::UnitZ()) *
                                  Eigen::AngleAxisd(-0.6 * deg, Eigen::Vector3d::UnitY()) *
                                  Eigen::AngleAxisd(0.8 * deg, Eigen::Vector3d::UnitX()))
                                     .toRotationMatrix();
  c.lidar.T_imu_lidar.translation() = Eigen::Vector3d(0.03, -0.02, 0.09);
  if (spec.camera) {
    CameraCalibration cam;
    cam.width = 640;
    cam.height = 480;
    cam.fx = cam.fy = 400.0;
    cam.cx = 320.0;
    cam.cy = 240.0;
    if (spec.camera_distortion) cam.distortion = {-0.12, 0.02, 1e-4, -2e-4};
    cam.rate_hz = ls.rate_hz;
    Eigen::Matrix3d optical_to_body;  // camera z forward = body x, x right = -y, y down = -z
    optical_to_body << 0, 0, 1, -1, 0, 0, 0, -1, 0;
    cam.T_imu_cam.linear() = (Eigen::AngleAxisd(0.6 * deg, Eigen::Vector3d::UnitZ()) *
                              Eigen::AngleAxisd(-1.1 * deg, Eigen::Vector3d::UnitY()) *
                              Eigen::AngleAxisd(0.8 * deg, Eigen::Vector3d::UnitX()))
                                 .toRotationMatrix() *
                             optical_to_body;
    cam.T_imu_cam.translation() = Eigen::Vector3d(0.08, -0.03, 0.02);
    c.camera = cam;
  }
  return c;
}

class Generator {
 public:
  explicit Generator(const SequenceSpec& spec)
      : spec_(spec),
        layout_(make_layout({spec.scene, spec.motion, spec.seconds, spec.seed, spec.movers,
                             spec.crowd, spec.dense_crowd})),
        trajectory_(layout_.trajectory),
        pattern_(LidarPattern::from_name(spec.lidar)),
        calib_(sim_calibration(spec, pattern_)) {
    ImuSynthesisSettings imu_settings;
    imu_settings.noise = spec.imu_noise;
    imu_ = synthesize_imu(trajectory_, calib_.imu, calib_.gravity, spec.seconds, spec.t0_ns,
                          spec.seed, imu_settings);
    if (calib_.camera) renderer_ = CameraRenderer(*calib_.camera);
  }

  const SequenceSpec& spec() const { return spec_; }
  const Calibration& calibration() const { return calib_; }
  const World& world() const { return layout_.world; }
  const Layout& layout() const { return layout_; }
  const Trajectory& trajectory() const { return trajectory_; }
  const LidarPattern& lidar() const { return pattern_; }
  const ImuSequence& imu() const { return imu_; }
  double range_noise() const { return pattern_.settings().range_noise; }

  int scan_count() const {
    return static_cast<int>(std::floor(spec_.seconds * pattern_.settings().rate_hz + 1e-9));
  }
  TimeNs scan_start_ns(int k) const { return spec_.t0_ns + s_to_ns(k * pattern_.period()); }
  TimeNs scan_end_ns(int k) const { return scan_start_ns(k + 1); }
  /// Seconds since the sequence start.
  double seconds_of(TimeNs stamp) const { return seconds_between(spec_.t0_ns, stamp); }

  /// The true body pose T_WB at a stamp.
  StampedPose pose_at(TimeNs stamp) const {
    const TrajectoryState s = trajectory_.at(seconds_of(stamp));
    StampedPose p;
    p.stamp_ns = stamp;
    p.q = Eigen::Quaterniond(s.R).normalized();
    p.p = s.p;
    return p;
  }

  /// Scan k: every ray cast with the body pose and the movers at its own time. Noise comes
  /// from a stream of its own per scan, so scans can be generated in any order.
  void scan(int k, SimScan& out) {
    DLIVO_ENSURE(k >= 0, "generator: negative scan index");
    pattern_.rays(k, rays_);
    const LidarPatternSettings& ls = pattern_.settings();
    Rng noise(spec_.seed, stream::kLidarNoise + static_cast<std::uint64_t>(k));
    out.scan.start_ns = scan_start_ns(k);
    out.scan.end_ns = scan_end_ns(k);
    out.scan.points.clear();
    out.labels.clear();
    out.instances.clear();
    out.world_clean.clear();
    const double t_scan = seconds_of(out.scan.start_ns);
    double last_t = std::numeric_limits<double>::quiet_NaN();
    Eigen::Isometry3d T_WL = Eigen::Isometry3d::Identity();
    Hit hit;
    for (const LidarRay& ray : rays_) {
      const double t = t_scan + ray.t;
      if (!(t == last_t)) {  // firings share a time: pose once per firing
        T_WL = trajectory_.at(t).pose() * calib_.lidar.T_imu_lidar;
        snapshot_.pose(layout_.world.movers, t);
        last_t = t;
      }
      const Eigen::Vector3d o = T_WL.translation();
      const Eigen::Vector3d d = T_WL.linear() * ray.dir;
      // A surface nearer than min_range still blocks the beam: no return at all then.
      if (!layout_.world.intersect(snapshot_, o, d, 1e-4, ls.max_range, hit)) continue;
      if (hit.t < ls.min_range) continue;
      const double r = hit.t + ls.range_noise * noise.normal();
      LidarPoint p;
      p.p = (ray.dir * r).cast<float>();
      p.intensity = 255.0f * luminance(hit.color());
      p.t = static_cast<float>(ray.t);
      out.scan.points.push_back(p);
      out.labels.push_back(hit.dynamic() ? 1 : 0);
      out.instances.push_back(static_cast<std::uint8_t>(std::min(hit.instance, 255)));
      out.world_clean.push_back((o + hit.t * d).cast<float>());
    }
  }

  bool has_camera() const { return calib_.camera.has_value(); }

  /// The camera frame of scan k, at the scan end (global shutter); with `instances`, the
  /// ground-truth mover per pixel as well (CameraRenderer::render).
  void image(int k, Image& out, std::vector<std::uint8_t>* instances = nullptr) {
    DLIVO_ENSURE(has_camera(), "generator: the spec has no camera");
    const TimeNs stamp = scan_end_ns(k);
    const double t = seconds_of(stamp);
    snapshot_.pose(layout_.world.movers, t);
    renderer_.render(layout_.world, snapshot_, trajectory_.at(t).pose(), stamp, out, instances);
  }

  /// Movers posed at `t` seconds (for ground-truth checks); valid until the next call of
  /// scan(), image() or movers_at().
  const MoverSnapshot& movers_at(double t) {
    snapshot_.pose(layout_.world.movers, t);
    return snapshot_;
  }

 private:
  SequenceSpec spec_;
  Layout layout_;
  Trajectory trajectory_;
  LidarPattern pattern_;
  Calibration calib_;
  ImuSequence imu_;
  CameraRenderer renderer_;
  std::vector<LidarRay> rays_;
  MoverSnapshot snapshot_;
};

/// A whole sequence in memory (small runs, tests).
struct Sequence {
  Calibration calibration;
  std::vector<SimScan> scans;
  std::vector<Image> images;  ///< empty without a camera
  ImuSequence imu;
  std::vector<StampedPose> poses;  ///< T_WB at every scan end
};

inline Sequence generate(const SequenceSpec& spec) {
  Generator gen(spec);
  Sequence seq;
  seq.calibration = gen.calibration();
  seq.imu = gen.imu();
  const int n = gen.scan_count();
  seq.scans.resize(static_cast<std::size_t>(n));
  if (gen.has_camera()) seq.images.resize(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    gen.scan(k, seq.scans[static_cast<std::size_t>(k)]);
    if (gen.has_camera()) gen.image(k, seq.images[static_cast<std::size_t>(k)]);
    seq.poses.push_back(gen.pose_at(gen.scan_end_ns(k)));
  }
  return seq;
}

}  // namespace dlivo::sim
