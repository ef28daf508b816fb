// dlivo_eval's evaluation of a dlivo_run output folder against a sequence's gt/ folder: ATE,
// end-to-start error, label metrics and map SRR / RNR, each present or absent ("n/a").
#pragma once

#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <dlivo/eval.hpp>
#include <dlivo/io.hpp>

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

/// Everything dlivo_eval reports about one run; an absent part carries why in `notes`.
struct RunReport {
  std::optional<double> est_end_to_start;  ///< even without ground truth
  std::optional<TrajectoryPart> trajectory;
  std::optional<LabelPart> labels;
  std::optional<MapPart> map;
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
  } else if (!is_file(gt / "static_points.pcd")) {
    rep.notes.push_back("map: n/a (no gt/static_points.pcd in the sequence)");
  } else {
    MapPart part;
    part.voxel_size = voxel_settings.voxel_size;
    part.grid_offset = voxel_settings.grid_offset;
    const auto map = dlivo::io::read_ply(map_path);
    const auto gt_points = dlivo::io::read_pcd_xyz(gt / "static_points.pcd");
    part.map_points = map.points.size();
    part.gt_points = gt_points.size();
    part.aligned = alignment.has_value();
    if (!part.aligned) rep.notes.push_back("map: compared unaligned (no ATE alignment available)");
    part.metrics = dlivo::eval::voxel_metrics(
        gt_points, map.points, voxel_settings,
        alignment ? alignment->isometry() : Eigen::Isometry3d::Identity());
    rep.map = part;
  }
  return rep;
}

}  // namespace dlivo_eval
