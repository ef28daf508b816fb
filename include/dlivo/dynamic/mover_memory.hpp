// MoverMemory: beyond the paper. Remember where movers were confirmed dynamic, so that a
// pedestrian who stops for a few seconds keeps its dynamic label instead of turning stable
// (and leaking into the map) once the short-term window holds only its resting pose.
//
// The memory is a voxel set refreshed only by points of clusters the consistency check
// accepted (moving evidence), never by the points it relabels itself, so it fades exactly
// `duration` seconds after the mover last moved. Voxels that are part of recent static
// structure are never relabelled, so a walk past a wall does not mark the wall dynamic.
#pragma once

#include <Eigen/Core>
#include <algorithm>

#include <dlivo/dynamic/recent_voxels.hpp>

namespace dlivo::dynamic {

struct MoverMemorySettings {
  bool enabled = true;      ///< false: no memory; a mover that stops reads static at once
  double duration = 3.0;    ///< a confirmed mover stays dynamic this long after it stops [s]
  double voxel_size = 0.2;  ///< voxel of the memory [m]
  /// With a moving sensor a stable reading is overridden only this long after the last
  /// confirmation (pending points still get `duration`) [s]: the memory cannot tell a stopped
  /// mover from structure the mover uncovered that the sensor had never seen before (the floor
  /// under a passer-by's feet, a wall behind them), so the trail it keeps is short.
  double moving_sensor_duration = 1.0;
  /// The points the memory relabels seed a growth of this many hops of consistency.grow_radius
  /// through the scan's static points off structure (memory_growth.hpp) [count]; 0: off. On
  /// the 20 s OS1-32 dense-crowd walks (odometry, --no-vio) it took label recall 0.831 -> 0.885
  /// and 0.848 -> 0.896 for precision 0.984 -> 0.981 and 0.983 -> 0.980. The occupancy test
  /// that bounds it needs a return within 5 cm 0.5 s earlier, which a repeating pattern gives
  /// on structure and a non-repetitive one often does not: those sensors' defaults turn it off.
  int grow_steps = 3;
};

class MoverMemory {
 public:
  explicit MoverMemory(const MoverMemorySettings& s = {}) { configure(s); }
  void configure(const MoverMemorySettings& s) {
    settings_ = s;
    voxels_.set_voxel_size(s.voxel_size);
  }
  const MoverMemorySettings& settings() const { return settings_; }

  /// Record a point of an accepted dynamic cluster at time t. `was_occupied(lo, hi)` is asked
  /// once per new stay, whether the voxel box [lo, hi] held anything before the mover came:
  /// such a voxel holds structure too (a floor under the feet) and is never relabelled.
  template <typename WasOccupied>
  void remember(const Eigen::Vector3f& p, float t, WasOccupied&& was_occupied) {
    if (!voxels_.mark(p, t)) return;
    Eigen::Vector3f lo, hi;
    voxels_.voxel_box(p, lo, hi);
    voxels_.set_flag(p, was_occupied(lo, hi) ? 1 : 0);
  }
  /// Whether p's memory voxel held structure before the mover came (see remember()).
  bool shared_with_structure(const Eigen::Vector3f& p) const { return voxels_.flag(p) != 0; }
  /// `keep` [s]: how far back confirmations must stay queryable (the delayed queue's span).
  void begin_frame(std::uint32_t frame) { voxels_.begin_frame(frame); }
  void end_frame(float t_now, float keep = 0.0f) {
    const float horizon = std::max(static_cast<float>(settings_.duration), keep);
    if (++frames_ % 10 == 0) voxels_.prune(t_now - horizon);
  }

  /// Whether p lies where a mover was confirmed within the memory's duration before t_now,
  /// in a voxel that held no structure before it came.
  bool holds(const Eigen::Vector3f& p, float t_now) const {
    return holds_for(p, t_now, settings_.duration);
  }
  /// holds() with another duration [s] (at most the memory's own).
  bool holds_for(const Eigen::Vector3f& p, float t_now, double duration) const {
    return settings_.enabled && !voxels_.empty() &&
           voxels_.recent(p, t_now - static_cast<float>(std::min(duration, settings_.duration))) &&
           !shared_with_structure(p);
  }
  /// Whether a mover was confirmed at p at or after `since`, whether or not the memory is
  /// enabled for relabelling (the delayed queue asks this about its points' own times).
  bool confirmed_since(const Eigen::Vector3f& p, float since) const {
    return !voxels_.empty() && voxels_.recent(p, since) && !shared_with_structure(p);
  }
  /// When the mover's current stay at p began [s] (+infinity if none).
  float arrival(const Eigen::Vector3f& p) const { return voxels_.streak_start(p); }
  /// The memory voxel of p: every answer above is the same for points of one voxel.
  VoxelKey key_of(const Eigen::Vector3f& p) const { return voxels_.key_of(p); }
  bool empty() const { return voxels_.empty(); }
  void shift_times(float dt) { voxels_.shift_times(dt); }
  void clear() { voxels_.clear(); }

 private:
  MoverMemorySettings settings_;
  RecentVoxels voxels_;
  unsigned frames_ = 0;
};

}  // namespace dlivo::dynamic
