// lio::EstimatorHealth: what went wrong with the estimator's input or state without stopping
// it (IMU gaps and disorder, LiDAR dropouts, empty or corrupt scans, divergence and
// re-initialisation), the divergence bounds, and the warnings a run reports from them.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

namespace dlivo::lio {

/// When the filter counts as diverged, and how it restarts. A diverged filter is restarted
/// from the last pose a scan confirmed (constant-velocity extrapolated to now) with an
/// inflated covariance, instead of handing out poses that only get worse.
struct DivergenceSettings {
  bool enabled = true;  ///< false: divergence is neither detected nor handled
  /// Faster than any handheld rig or road vehicle we support: a velocity state beyond it is
  /// an integration that ran away [m/s].
  double max_speed = 40.0;
  /// A position standard deviation beyond this means the filter no longer knows where it is
  /// (hours of IMU-only propagation, or a covariance blown up by bad numerics) [m].
  double max_position_std = 50.0;
  /// A scan is inconsistent with the map when, of its downsampled points, fewer than this
  /// share find a plane at the predicted pose (a healthy scan in a mapped area matches far
  /// more; the first association gate is first_association_gate) [0..1] ...
  double min_match_share = 0.05;
  /// ... or when its normalised innovation, sum(w r^2) / n over the residuals at the
  /// predicted pose, exceeds this chi-square(1) bound per residual (w is the inverse residual
  /// variance, so a consistent scan gives about 1; 9 is three sigma on average) [].
  double max_normalised_innovation = 9.0;
  /// Consecutive inconsistent scans (with enough points to judge) that declare divergence [].
  int inconsistent_scans = 5;
  /// Scans with fewer update points than this are not judged (an empty or blanked scan says
  /// nothing about the state) [].
  int min_points_to_judge = 100;
  /// Standard deviations of the restart (rad, m, m/s): wide enough for the time lost since
  /// the last good scan, narrow enough for the first association gate.
  double restart_rotation_std = 0.05;
  double restart_position_std = 0.3;
  double restart_velocity_std = 1.0;
};

/// Things that went wrong but did not stop the estimator.
struct EstimatorHealth {
  int imu_gaps = 0;                 ///< gaps longer than max_imu_gap
  double longest_imu_gap = 0.0;     ///< [s]
  int imu_rejected = 0;             ///< samples out of order, duplicated or non-finite
  int imu_lagging_scans = 0;        ///< scans ending after the last IMU sample (held input)
  int skipped_updates = 0;          ///< scans with too few residuals (propagated only)
  int imu_only_steps = 0;           ///< propagations without a scan (LiDAR dropout)
  int fast_rotations = 0;           ///< stretches of gyro rate above fast_rotation_rate
  double peak_rotation_rate = 0.0;  ///< largest gyro norm seen [rad/s]
  int lidar_gaps = 0;               ///< gaps between scans longer than max_lidar_gap
  double longest_lidar_gap = 0.0;   ///< from one scan's end to the next one's start [s]
  int scans_rejected = 0;           ///< scans not after the previous one (duplicated, reordered)
  int empty_scans = 0;              ///< scans without a single valid return
  long nonfinite_points = 0;        ///< NaN / Inf returns dropped
  int inconsistent_scans = 0;       ///< scans that disagreed with the map (DivergenceSettings)
  int divergences = 0;              ///< times the filter was declared diverged
  int restarts = 0;                 ///< re-initialisations after a divergence
  int map_resets = 0;               ///< restarts that also began a new map (lost twice in a row)
  std::string last_divergence;      ///< why the last divergence was declared
  bool static_start = true;         ///< the initialisation window looked static
  std::string init_message;         ///< what the static initialisation found
};

/// One line per fault the health records, naming it (for a run's summary and stderr).
inline std::vector<std::string> health_warnings(const EstimatorHealth& h) {
  std::vector<std::string> w;
  char buf[256];
  if (h.imu_gaps > 0) {
    std::snprintf(buf, sizeof buf, "%d IMU gaps (longest %.3f s)", h.imu_gaps, h.longest_imu_gap);
    w.emplace_back(buf);
  }
  if (h.imu_rejected > 0)
    w.push_back(std::to_string(h.imu_rejected) +
                " IMU samples rejected (out of order, duplicated or not finite)");
  if (h.fast_rotations > 0) {
    std::snprintf(buf, sizeof buf, "%d fast rotations (peak %.1f rad/s)", h.fast_rotations,
                  h.peak_rotation_rate);
    w.emplace_back(buf);
  }
  if (h.lidar_gaps > 0) {
    std::snprintf(buf, sizeof buf, "%d LiDAR dropouts (longest %.3f s, carried on IMU)",
                  h.lidar_gaps, h.longest_lidar_gap);
    w.emplace_back(buf);
  }
  if (h.scans_rejected > 0)
    w.push_back(std::to_string(h.scans_rejected) +
                " scans rejected (stamp not after the previous scan: duplicated or out of order)");
  if (h.empty_scans > 0)
    w.push_back(std::to_string(h.empty_scans) + " empty scans (no valid return)");
  if (h.nonfinite_points > 0)
    w.push_back(std::to_string(h.nonfinite_points) + " non-finite (NaN / Inf) points dropped");
  if (h.skipped_updates > 0)
    w.push_back(std::to_string(h.skipped_updates) +
                " scans had too few matches for an update (IMU only)");
  if (h.divergences > 0)
    w.push_back("filter diverged " + std::to_string(h.divergences) +
                " times (last: " + h.last_divergence + "), restarted " +
                std::to_string(h.restarts) + " times from the last good pose" +
                (h.map_resets > 0 ? ", " + std::to_string(h.map_resets) + " with a new map" : ""));
  if (!h.static_start)
    w.emplace_back("the sensor was not at rest at the start: initialisation is approximate");
  return w;
}

}  // namespace dlivo::lio
