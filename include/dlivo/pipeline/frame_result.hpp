// What the pipeline hands out for each LiDAR scan: the pose, per-point labels, the points that
// entered the output map, late labels of earlier scans, stage times, and the run's health.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include <dlivo/core/types.hpp>
#include <dlivo/lio/health.hpp>
#include <dlivo/map/colored_map.hpp>
#include <dlivo/pipeline/camera_branch.hpp>
#include <dlivo/pipeline/stage_timing.hpp>

namespace dlivo::pipeline {

/// A label of an earlier scan decided during this frame: a point that waited in the delayed
/// queue, a static point that later scans saw through (it is relabelled dynamic), or a
/// dynamic point that later scans saw again in place (relabelled static).
struct LateLabel {
  std::uint64_t scan_id = 0;      ///< the scan's id (its position in the input order)
  std::uint32_t input_index = 0;  ///< the point's index in that scan's input
  PointLabel label = PointLabel::kUnknown;
};

/// Counters of one frame, for the summary and the progress line.
struct FrameCounts {
  std::size_t input = 0;                                         ///< returns in the scan
  std::size_t valid = 0;                                         ///< after range / NaN filtering
  std::size_t dynamic = 0;                                       ///< labelled dynamic this frame
  std::size_t pending = 0;                                       ///< waiting in the delayed queue
  std::size_t late_static = 0, late_dynamic = 0, discarded = 0;  ///< decided late this frame
  std::size_t residuals = 0;   ///< point-to-plane residuals of the LIO update
  std::size_t map_points = 0;  ///< points added to the output map
  /// Points taken back before they reached the output map: later scans saw through them.
  /// Each is relabelled dynamic in late_labels.
  std::size_t map_seen_through = 0;
  /// Dynamic points of earlier scans that later scans saw again in place: relabelled static
  /// in late_labels (PipelineSettings::seen_again).
  std::size_t seen_again = 0;
  std::size_t camera_colored = 0;  ///< of those, coloured from the camera image
};

struct FrameResult {
  std::uint64_t scan_id = 0;
  TimeNs start_ns = 0, end_ns = 0;
  bool has_pose = false;             ///< false while the estimator is not initialised
  StampedPose pose;                  ///< T_WB at scan end
  std::vector<std::uint8_t> labels;  ///< one per input point: 0 static, 1 dynamic, 2 unknown
  /// Entered the output map this frame: with the visibility filter on, points of the frame
  /// PipelineSettings::visibility.hold_frames earlier (each keeps its own image's colour).
  std::vector<map::ColoredPoint> new_map_points;
  std::vector<LateLabel> late_labels;
  FrameTiming timing;
  FrameCounts counts;
  CameraFrameInfo camera;  ///< the image used with this scan and what the VIO did
  /// The estimator judged this scan inconsistent with its map (lio::DivergenceSettings).
  bool inconsistent = false;
  bool restarted = false;  ///< the filter was declared diverged and restarted this frame
  /// Camera-only frames since the previous scan (images in a LiDAR dropout), in time order:
  /// T_WB at each image stamp, before this scan's pose in the trajectory.
  std::vector<StampedPose> gap_poses;
};

/// Faults seen so far in a run: the estimator's, and the camera's silences.
struct PipelineHealth {
  lio::EstimatorHealth estimator;
  int camera_gaps = 0;              ///< times no image came for longer than max_camera_gap
  double longest_camera_gap = 0.0;  ///< [s], up to the last scan (a stopped camera grows it)
  /// Images used without a scan (LiDAR dropouts), and of those the ones whose photometric
  /// update changed the state.
  int camera_only_frames = 0;
  int camera_only_updates = 0;
  /// Scans of which more than PipelineSettings::crowded_share of the valid points were
  /// labelled dynamic: less static scene left for the odometry.
  int crowded_scans = 0;
  double peak_dynamic_share = 0.0;  ///< [0..1]
  /// Longest stretch the estimated pose stayed still (below 2 cm/s): drift at rest shows
  /// here, and a long rest is worth knowing when judging the trajectory [s].
  double longest_rest = 0.0;
  double long_rest = 5.0;  ///< rests longer than this are reported [s]
};

/// One line per fault, naming it (the run's summary, stderr).
inline std::vector<std::string> health_warnings(const PipelineHealth& h) {
  std::vector<std::string> w = lio::health_warnings(h.estimator);
  char buf[160];
  if (h.crowded_scans > 0) {
    std::snprintf(buf, sizeof buf, "%d crowded scans (movers up to %.0f %% of the valid points)",
                  h.crowded_scans, 100.0 * h.peak_dynamic_share);
    w.emplace_back(buf);
  }
  if (h.longest_rest > h.long_rest) {
    std::snprintf(buf, sizeof buf, "the sensor was at rest for %.1f s", h.longest_rest);
    w.emplace_back(buf);
  }
  if (h.camera_only_frames > 0) {
    std::snprintf(buf, sizeof buf,
                  "%d images without a scan (LiDAR dropout): the camera updated the state "
                  "from %d of them",
                  h.camera_only_frames, h.camera_only_updates);
    w.emplace_back(buf);
  }
  if (h.camera_gaps > 0) {
    std::snprintf(buf, sizeof buf, "%d camera gaps (longest %.3f s without an image)",
                  h.camera_gaps, h.longest_camera_gap);
    w.emplace_back(buf);
  }
  return w;
}

}  // namespace dlivo::pipeline
