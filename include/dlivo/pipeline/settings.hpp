// Settings of the composed system, and their defaults for a given LiDAR traits struct.
#pragma once

#include <dlivo/core/calibration.hpp>
#include <dlivo/dynamic/settings.hpp>
#include <dlivo/lio/estimator.hpp>
#include <dlivo/map/colored_map.hpp>
#include <dlivo/map/visibility_filter.hpp>
#include <dlivo/pipeline/camera_branch.hpp>
#include <dlivo/pipeline/camera_roles.hpp>
#include <dlivo/sensors/avia.hpp>
#include <dlivo/sensors/generic.hpp>
#include <dlivo/sensors/mid360.hpp>
#include <dlivo/sensors/os1_32.hpp>
#include <dlivo/sensors/traits.hpp>

namespace dlivo::pipeline {

/// A point labelled dynamic that later static returns see again in place (a return at its
/// range, in its direction cell) `min_seen` times, and that none sees through, is structure
/// the detector mistook, most often a surface a mover had hidden and just uncovered, which
/// reads as new next to the mover: it is relabelled static. A mover does not stay in place
/// for its own later returns, and those are labelled dynamic, so they never count.
struct SeenAgainSettings {
  bool enabled = true;
  int min_seen = 3;  ///< later scans that must see the point in place [count]
};

struct PipelineSettings {
  bool dynamic = true;       ///< false: every valid point is static (the static-world baseline)
  bool time_delayed = true;  ///< false: unknown points are classified at once (paper's w/o TD)
  bool vio = true;           ///< false: no photometric update (the map is still coloured)
  /// What each labelled point does for the camera branch (camera_roles.hpp): depth and visual
  /// map points, the photometric patch mask, the colouring mask; the LIO is not affected.
  CameraRoleSettings camera_roles;
  /// true: the LIO update also registers the points still pending a decision (only static
  /// ones ever enter the maps). A pending point is no known mover, and the points that wait
  /// are mostly sparse, far structure (on a Mid-360 street drive: median range 30 m against
  /// 13 m for all points, four times the share below the horizon: the road and facades far
  /// ahead): without them a vehicle's height drifts. Movers among them find no plane of the
  /// static map and fall out of the update at its plane-fit and residual gates.
  bool lio_uses_pending = true;
  /// true (with lio_uses_pending): the LIO map takes the registered pending points at once
  /// instead of when they are released static (the output map still waits for the decision).
  /// On a repeating pattern a point waits mostly at its first sightings, structure the motion
  /// uncovers, which the registration needs before the queue's 0.2-0.6 s are up: on the 20 s
  /// OS1-32 office walks (`--no-vio`) ATE 0.175 -> 0.139 and 0.169 -> 0.139 cm, crowd walk
  /// 0.190 -> 0.162, dense crowds 0.294 -> 0.278 and 0.312 -> 0.292. On a non-repetitive one
  /// sparse movers wait all their lives: Avia walks 1.61 -> 1.82 and 1.38 -> 1.88 cm, Mid-360
  /// drives 0.66 -> 0.78 and 0.56 -> 0.86 cm, so those sensors' defaults turn it off.
  bool lio_maps_pending = true;
  CameraBranchSettings camera;  ///< VIO, image buffering and map colouring
  /// Images that no scan takes (a LiDAR dropout) are camera-only frames: the IMU predicts
  /// the state to each one and the VIO updates it, and its pose joins the trajectory (with
  /// vio on). false (ablation): the same frames and poses on the IMU prediction alone.
  bool vio_in_dropouts = true;
  /// With a camera in the calibration, longer stretches without an image are reported [s].
  double max_camera_gap = 0.5;
  /// Scans with a larger share of valid points labelled dynamic are reported [0..1]: an
  /// office walk has up to 8 % movers, the --crowd walk up to 26 %, the --dense-crowd walk
  /// up to 63 % (generator truth).
  double crowded_share = 0.15;

  lio::EstimatorSettings lio;
  dynamic::DetectorSettings detector;
  map::ColoredMapSettings output_map;
  /// With the dynamic detector on, new output-map points wait and are dropped when later
  /// scans see through them (a mover the detector missed); `enabled` false: no wait.
  map::VisibilityFilterSettings visibility;
  /// With the visibility filter on, this frame's dynamic points wait too, tested by later
  /// scans' static returns the same way (same cells, margins and wait).
  SeenAgainSettings seen_again;
};

/// The defaults, with the overrides a sensor's traits struct states.
template <typename LidarTraits>
PipelineSettings default_settings() {
  PipelineSettings s;
  s.lio.downsample_voxel = sensors::downsample_voxel_or<LidarTraits>(s.lio.downsample_voxel);
  s.lio.map.voxel_size = sensors::map_voxel_or<LidarTraits>(s.lio.map.voxel_size);
  s.detector.short_term.window =
      sensors::short_term_window_or<LidarTraits>(s.detector.short_term.window);
  s.detector.short_term.voxel_size =
      sensors::short_term_voxel_or<LidarTraits>(s.detector.short_term.voxel_size);
  s.detector.st_normal.repeating_pattern =
      LidarTraits::kPattern != sensors::ScanPattern::kNonRepetitive;
  // A non-repetitive pattern seldom returns to a direction cell, so a waiting point gathers
  // few votes and waits the whole hold: there only points next to dynamic ones wait (letting
  // every point wait cost 4-6 ms per frame on the Avia and Mid-360 walks and drives for an RNR
  // change of 0 to 0.4 points).
  if (LidarTraits::kPattern == sensors::ScanPattern::kNonRepetitive) {
    s.visibility.near_dynamic_cell = 1.0;
    // The occupancy test that bounds the memory's growth seldom finds a return of a sparse
    // rosette 0.5 s back on structure: on the Avia office walks the growth cost 3-4 points of
    // precision for 0.6-1.6 points of recall (4 steps; Mid-360 drive: F1 down by 0.01-0.04).
    s.detector.memory.grow_steps = 0;
    s.lio_maps_pending = false;
  }
  return s;
}

/// The defaults for the LiDAR model a calibration names (the generic ones for other models).
inline PipelineSettings default_settings_for(const Calibration& calib) {
  const std::string& model = calib.lidar.model;
  if (model == sensors::Os1_32::kName) return default_settings<sensors::Os1_32>();
  if (model == sensors::Avia::kName) return default_settings<sensors::Avia>();
  if (model == sensors::Mid360::kName) return default_settings<sensors::Mid360>();
  return default_settings<sensors::GenericLidar>();
}

}  // namespace dlivo::pipeline
