// dlivo_eval's evaluation of a dlivo_run output folder against a sequence's gt/ folder: ATE,
// end-to-start error, label metrics, map SRR / RNR and the colours taken from movers, each
// present or absent ("n/a").
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include <dlivo/camera/equidistant.hpp>
#include <dlivo/camera/pinhole.hpp>
#include <dlivo/core/voxel_key.hpp>
#include <dlivo/eval.hpp>
#include <dlivo/io.hpp>
#include <dlivo/io/calib_yaml.hpp>
#include <dlivo/io/image.hpp>

namespace dlivo_eval {

namespace fs = std::filesystem;

struct TrajectoryPart {
  dlivo::eval::AteResult ate;
  double end_to_start = 0;     ///< of the estimate [m]
  double gt_end_to_start = 0;  ///< of the ground truth over the same span [m]
};

struct LabelPart {
  dlivo::eval::LabelCounts counts;
  dlivo::eval::LabelMetrics metrics;
  std::size_t run_only = 0;  ///< label files of the run without ground truth
  std::size_t gt_only = 0;   ///< ground-truth label files the run did not write
};

struct MapPart {
  dlivo::eval::VoxelMetrics metrics;
  double voxel_size = 0.1;    ///< [m]
  double grid_offset = 0.25;  ///< [voxels]
  /// moved before voxelising by the alignment of the whole poses (eval/pose_alignment.hpp;
  /// the ATE's position-only alignment leaves the rotation about a straight path free)
  bool aligned = false;
  std::size_t map_points = 0;
  std::size_t gt_points = 0;
};

/// Where the camera colours of the map came from: a colour is a mover's when the pixel it was
/// read at (the point projected with the run's own pose at the image's stamp, as dlivo_run
/// coloured it), or one of its 8 neighbours, shows a mover in gt/cam0_instances/.
struct ColorPart {
  std::size_t colored_points = 0;  ///< map points with a camera colour, scored
  std::size_t mover_points = 0;    ///< of those, coloured from a mover
  std::size_t colored_voxels = 0;  ///< voxels (voxel_size) holding a camera-coloured point
  std::size_t mover_voxels = 0;    ///< of those, holding one coloured from a mover
  std::size_t unmatched = 0;       ///< coloured points whose image or pose was not found: unscored
  /// Where the mover colours sit, when the ground-truth clouds are there (after the alignment
  /// of the map part): on a mover's own return (within `near_distance` of a point of
  /// gt/dynamic_points.pcd and not of gt/static_points.pcd: a mover point the cleaning kept),
  /// or on static structure (within it of a static point: coloured through a mover).
  std::optional<std::size_t> mover_on_movers, mover_on_static;
  double near_distance = 0.03;                   ///< [m]
  std::vector<Eigen::Vector3f> mover_positions;  ///< of the mover-coloured points (map frame)
  double voxel_size = 0.1;                       ///< [m]
  double point_share() const {
    return colored_points ? static_cast<double>(mover_points) / colored_points : 0.0;
  }
  double voxel_share() const {
    return colored_voxels ? static_cast<double>(mover_voxels) / colored_voxels : 0.0;
  }
};

/// Everything dlivo_eval reports about one run; an absent part carries why in `notes`.
struct RunReport {
  std::optional<double> est_end_to_start;  ///< even without ground truth
  std::optional<TrajectoryPart> trajectory;
  std::optional<LabelPart> labels;
  std::optional<MapPart> map;
  std::optional<ColorPart> color;
  std::vector<std::string> notes;
};

inline bool is_file(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}
inline bool is_dir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

/// The label part: run/labels/<stamp>.bin paired with gt/labels/<stamp>.bin by file name.
inline std::optional<LabelPart> evaluate_labels(const fs::path& run_labels,
                                                const fs::path& gt_labels,
                                                std::vector<std::string>& notes) {
  if (!is_dir(run_labels)) {
    notes.push_back("labels: n/a (no labels/ in the run folder)");
    return std::nullopt;
  }
  if (!is_dir(gt_labels)) {
    notes.push_back("labels: n/a (no gt/labels/ in the sequence)");
    return std::nullopt;
  }
  std::map<std::string, fs::path> run, gt;  // sorted by name = by stamp for equal digit counts
  for (const auto& e : fs::directory_iterator(run_labels))
    if (e.path().extension() == ".bin") run[e.path().filename().string()] = e.path();
  for (const auto& e : fs::directory_iterator(gt_labels))
    if (e.path().extension() == ".bin") gt[e.path().filename().string()] = e.path();
  LabelPart part;
  for (const auto& [name, path] : run) {
    const auto it = gt.find(name);
    if (it == gt.end()) {
      ++part.run_only;
      continue;
    }
    const auto g = dlivo::io::read_labels(it->second);
    const auto r = dlivo::io::read_labels(path);
    DLIVO_ENSURE(g.size() == r.size(), path.string() + ": " + std::to_string(r.size()) +
                                           " labels, but the ground truth " + it->second.string() +
                                           " has " + std::to_string(g.size()));
    dlivo::eval::accumulate_labels(part.counts, g, r);
  }
  for (const auto& [name, path] : gt) part.gt_only += run.count(name) == 0;
  if (part.counts.scans == 0) {
    notes.push_back(
        "labels: n/a (no label file of the run has a ground-truth file of the same name)");
    return std::nullopt;
  }
  if (part.run_only > 0 || part.gt_only > 0) {
    notes.push_back("labels: " + std::to_string(part.run_only) +
                    " run scans without ground truth, " + std::to_string(part.gt_only) +
                    " ground-truth scans without run labels");
  }
  part.metrics = dlivo::eval::label_metrics(part.counts);
  return part;
}

/// The entry of `sorted` (ascending) nearest to `t` within `tolerance`, or -1.
inline std::ptrdiff_t nearest_stamp(const std::vector<dlivo::TimeNs>& sorted, dlivo::TimeNs t,
                                    dlivo::TimeNs tolerance) {
  if (sorted.empty()) return -1;
  const std::size_t i = dlivo::eval::detail::nearest_stamp(sorted, t);
  const dlivo::TimeNs gap = sorted[i] > t ? sorted[i] - t : t - sorted[i];
  return gap <= tolerance ? static_cast<std::ptrdiff_t>(i) : -1;
}

/// The colour part: every camera-coloured point of the map (its color_time) projected into
/// the ground-truth instance image of that stamp with the run's pose then.
template <typename Camera>
ColorPart score_colors(const dlivo::io::PlyCloud& map, const std::vector<dlivo::StampedPose>& est,
                       const Camera& camera, const Eigen::Isometry3d& T_imu_cam,
                       const fs::path& instance_dir, double voxel_size) {
  std::vector<dlivo::TimeNs> image_stamps;
  std::map<dlivo::TimeNs, fs::path> image_files;
  for (const auto& e : fs::directory_iterator(instance_dir)) {
    if (e.path().extension() != ".png") continue;
    std::uint64_t ns = 0;
    if (!dlivo::io::detail::parse_uint64(e.path().stem().string(), ns)) continue;
    image_files[static_cast<dlivo::TimeNs>(ns)] = e.path();
  }
  for (const auto& [stamp, path] : image_files) image_stamps.push_back(stamp);
  // The camera pose of each estimated pose, by stamp (trajectory files are written in time
  // order, but do not rely on it).
  std::vector<std::size_t> order(est.size());
  for (std::size_t i = 0; i < est.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return est[a].stamp_ns < est[b].stamp_ns; });
  std::vector<dlivo::TimeNs> pose_stamps;
  std::vector<Eigen::Isometry3d> T_CW;
  for (const std::size_t i : order) {
    Eigen::Isometry3d T_WB = Eigen::Isometry3d::Identity();
    T_WB.linear() = est[i].q.normalized().toRotationMatrix();
    T_WB.translation() = est[i].p;
    pose_stamps.push_back(est[i].stamp_ns);
    T_CW.push_back((T_WB * T_imu_cam).inverse());
  }
  constexpr dlivo::TimeNs kTolerance = 1000000;  // 1 ms: a double seconds stamp rounds to ~0.2 us

  ColorPart part;
  part.voxel_size = voxel_size;
  const double inv = 1.0 / voxel_size;
  std::map<dlivo::TimeNs, dlivo::Image> images;                           // loaded on first use
  std::unordered_map<dlivo::VoxelKey, bool, dlivo::VoxelKeyHash> voxels;  // -> from a mover
  for (std::size_t i = 0; i < map.points.size(); ++i) {
    const double time = map.color_times[i];
    if (!(time > 0.0)) continue;
    const dlivo::TimeNs stamp = dlivo::s_to_ns(time);
    const std::ptrdiff_t img = nearest_stamp(image_stamps, stamp, kTolerance);
    const std::ptrdiff_t pose = nearest_stamp(pose_stamps, stamp, kTolerance);
    if (img < 0 || pose < 0) {
      ++part.unmatched;
      continue;
    }
    ++part.colored_points;
    const dlivo::TimeNs image_stamp = image_stamps[static_cast<std::size_t>(img)];
    auto loaded = images.find(image_stamp);
    if (loaded == images.end()) {
      dlivo::Image im = dlivo::io::read_image(image_files[image_stamp]);
      DLIVO_ENSURE(im.channels == 1,
                   image_files[image_stamp].string() + ": an instance image must have one channel");
      loaded = images.emplace(image_stamp, std::move(im)).first;
    }
    const dlivo::Image& inst = loaded->second;
    const Eigen::Vector3d p_C = T_CW[static_cast<std::size_t>(pose)] * map.points[i].cast<double>();
    Eigen::Vector2d u = Eigen::Vector2d::Zero();
    bool mover = false;
    if (camera.project(p_C, u)) {
      const long cx = std::lround(u.x()), cy = std::lround(u.y());
      for (long y = cy - 1; y <= cy + 1; ++y)
        for (long x = cx - 1; x <= cx + 1; ++x)
          if (x >= 0 && y >= 0 && x < inst.width && y < inst.height)
            mover = mover || inst.at(static_cast<int>(x), static_cast<int>(y)) != 0;
    }
    part.mover_points += mover;
    if (mover) part.mover_positions.push_back(map.points[i]);
    bool& voxel = voxels[dlivo::voxel_key(map.points[i], inv)];
    voxel = voxel || mover;
  }
  part.colored_voxels = voxels.size();
  for (const auto& [key, mover] : voxels) part.mover_voxels += mover;
  return part;
}

/// Whether some point of a cloud lies within `radius` of a query: the cloud hashed into
/// voxels of that edge, a query checks its own and the 26 around it.
class NearPoints {
 public:
  NearPoints(const std::vector<Eigen::Vector3f>& points, double radius)
      : radius2_(radius * radius), inv_(1.0 / radius) {
    for (const Eigen::Vector3f& p : points)
      if (p.allFinite()) cells_[dlivo::voxel_key(p.cast<double>(), inv_)].push_back(p);
  }
  bool near(const Eigen::Vector3d& q) const {
    const dlivo::VoxelKey c = dlivo::voxel_key(q, inv_);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const auto it = cells_.find({c.x + dx, c.y + dy, c.z + dz});
          if (it == cells_.end()) continue;
          for (const Eigen::Vector3f& p : it->second)
            if ((p.cast<double>() - q).squaredNorm() <= radius2_) return true;
        }
    return false;
  }

 private:
  double radius2_, inv_;
  std::unordered_map<dlivo::VoxelKey, std::vector<Eigen::Vector3f>, dlivo::VoxelKeyHash> cells_;
};

/// Sorts the mover colours of `part` onto movers and static structure (ColorPart).
inline void locate_mover_colors(ColorPart& part, const std::vector<Eigen::Vector3f>& gt_static,
                                const std::vector<Eigen::Vector3f>& gt_dynamic,
                                const Eigen::Isometry3d& map_to_gt) {
  const NearPoints on_static(gt_static, part.near_distance);
  const NearPoints on_dynamic(gt_dynamic, part.near_distance);
  std::size_t movers = 0, statics = 0;
  for (const Eigen::Vector3f& p : part.mover_positions) {
    const Eigen::Vector3d q = map_to_gt * p.cast<double>();
    const bool s = on_static.near(q);
    statics += s;
    movers += !s && on_dynamic.near(q);
  }
  part.mover_on_movers = movers;
  part.mover_on_static = statics;
}

/// The colour part of a run, or nullopt with a note saying what is missing.
inline std::optional<ColorPart> evaluate_colors(const dlivo::io::PlyCloud& map,
                                                const fs::path& run_dir, const fs::path& seq_dir,
                                                double voxel_size,
                                                std::vector<std::string>& notes) {
  const fs::path instances = seq_dir / "gt" / "cam0_instances";
  if (map.color_times.empty()) {
    notes.push_back("colours: n/a (static_map.ply has no color_time property)");
    return std::nullopt;
  }
  if (!is_dir(instances)) {
    notes.push_back("colours: n/a (no gt/cam0_instances/ in the sequence)");
    return std::nullopt;
  }
  if (!is_file(run_dir / "trajectory.tum") || !is_file(seq_dir / "calib.yaml")) {
    notes.push_back("colours: n/a (needs the run's trajectory.tum and the sequence's calib.yaml)");
    return std::nullopt;
  }
  const dlivo::Calibration calib = dlivo::io::read_calibration(seq_dir / "calib.yaml");
  if (!calib.camera) {
    notes.push_back("colours: n/a (calib.yaml has no camera)");
    return std::nullopt;
  }
  const auto est = dlivo::io::read_tum(run_dir / "trajectory.tum");
  const dlivo::CameraCalibration& cam = *calib.camera;
  if (cam.model == "equidistant")
    return score_colors(map, est, dlivo::camera::FisheyeCamera<double>(cam), cam.T_imu_cam,
                        instances, voxel_size);
  return score_colors(map, est, dlivo::camera::PinholeCamera<double>(cam), cam.T_imu_cam, instances,
                      voxel_size);
}

/// Evaluates RUN_DIR against SEQ_DIR/gt. Missing files give "n/a" notes; malformed files
/// throw dlivo::Error.
inline RunReport evaluate_run(const fs::path& run_dir, const fs::path& seq_dir,
                              const dlivo::eval::VoxelMetricsSettings& voxel_settings,
                              const dlivo::eval::AteSettings& ate_settings = {}) {
  DLIVO_ENSURE(is_dir(run_dir), run_dir.string() + ": run folder not found");
  DLIVO_ENSURE(is_dir(seq_dir), seq_dir.string() + ": sequence folder not found");
  const fs::path gt = seq_dir / "gt";
  RunReport rep;

  std::optional<dlivo::eval::Similarity> alignment;
  const fs::path est_path = run_dir / "trajectory.tum";
  if (!is_file(est_path)) {
    rep.notes.push_back("trajectory: n/a (no trajectory.tum in the run folder)");
  } else {
    const auto est = dlivo::io::read_tum(est_path);
    rep.est_end_to_start = dlivo::eval::end_to_start_error(est);
    if (!is_file(gt / "trajectory.tum")) {
      rep.notes.push_back("ATE: n/a (no gt/trajectory.tum in the sequence)");
    } else if (est.size() < 3) {
      rep.notes.push_back("ATE: n/a (the estimate has fewer than 3 poses)");
    } else {
      const auto ref = dlivo::io::read_tum(gt / "trajectory.tum");
      TrajectoryPart part;
      part.ate = dlivo::eval::compute_ate(ref, est, ate_settings);
      part.end_to_start = *rep.est_end_to_start;
      const auto& pr = part.ate.pairs;
      part.gt_end_to_start = (ref[pr.ref.back()].p - ref[pr.ref.front()].p).norm();
      if (ate_settings.align) alignment = dlivo::eval::align_poses(ref, est, part.ate.pairs);
      rep.trajectory = part;
    }
  }

  rep.labels = evaluate_labels(run_dir / "labels", gt / "labels", rep.notes);

  const fs::path map_path = run_dir / "static_map.ply";
  if (!is_file(map_path)) {
    rep.notes.push_back("map: n/a (no static_map.ply in the run folder)");
    return rep;
  }
  const auto map = dlivo::io::read_ply(map_path);
  const Eigen::Isometry3d map_to_gt =
      alignment ? alignment->isometry() : Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3f> gt_points;
  if (!is_file(gt / "static_points.pcd")) {
    rep.notes.push_back("map: n/a (no gt/static_points.pcd in the sequence)");
  } else {
    MapPart part;
    part.voxel_size = voxel_settings.voxel_size;
    part.grid_offset = voxel_settings.grid_offset;
    gt_points = dlivo::io::read_pcd_xyz(gt / "static_points.pcd");
    part.map_points = map.points.size();
    part.gt_points = gt_points.size();
    part.aligned = alignment.has_value();
    if (!part.aligned) rep.notes.push_back("map: compared unaligned (no ATE alignment available)");
    part.metrics = dlivo::eval::voxel_metrics(gt_points, map.points, voxel_settings, map_to_gt);
    rep.map = part;
  }
  rep.color = evaluate_colors(map, run_dir, seq_dir, voxel_settings.voxel_size, rep.notes);
  if (rep.color && rep.map && is_file(gt / "dynamic_points.pcd"))
    locate_mover_colors(*rep.color, gt_points, dlivo::io::read_pcd_xyz(gt / "dynamic_points.pcd"),
                        map_to_gt);
  return rep;
}

}  // namespace dlivo_eval
