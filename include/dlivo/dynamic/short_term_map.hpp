// ShortTermMap: the last `window` seconds of motion-compensated world points, dense (not
// downsampled, not dynamic-filtered), each with its time, for 4D neighbourhood search.
//
// Scans enter and leave whole: inserting a scan appends its points to the voxel chains and
// expires the scans that fell out of the window by popping their runs from the chain fronts;
// correcting the newest scan's pose retracts its runs from the chain backs and re-inserts it.
// No step rebuilds the structure or touches points of other scans.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/search/timed_voxel_grid.hpp>
#include <dlivo/search/voxel_hash.hpp>

namespace dlivo::dynamic {

struct ShortTermMapSettings {
  double window = 1.0;       ///< keep scans whose end is less than this before the newest's [s]
  double voxel_size = 0.16;  ///< voxel edge of the search index [m]; speed only, not results
};

class ShortTermMap {
 public:
  explicit ShortTermMap(const ShortTermMapSettings& settings = {}) { configure(settings); }

  void configure(const ShortTermMapSettings& settings) {
    DLIVO_ENSURE(settings.window > 0.0, "ShortTermMap: window must be positive");
    DLIVO_ENSURE(num_scans() == 0, "ShortTermMap: configure only while empty");
    settings_ = settings;
    grid_.set_voxel_size(static_cast<float>(settings.voxel_size));
  }
  const ShortTermMapSettings& settings() const { return settings_; }

  /// Pre-size for `points_per_scan` points per scan over the window's scans.
  void reserve(std::size_t points_per_scan, std::size_t scans) {
    grid_.reserve(points_per_scan * scans, points_per_scan, points_per_scan, scans + 2);
    newest_.reserve(points_per_scan);
    scans_.reserve(scans + 2);
  }

  /// Expire the scans that leave the window at `end_time`, then insert this scan's points
  /// (those with a non-zero mask entry; all if mask is null).
  void insert_scan(const Eigen::Vector3f* points, const double* times, const std::uint8_t* mask,
                   std::size_t n, const Eigen::Vector3d& origin, double end_time) {
    DLIVO_ENSURE(scans_.empty() || end_time > scans_.back().end_time,
                 "ShortTermMap: scans must arrive in increasing end time");
    if (scans_.empty() && grid_.num_points() == 0) epoch_ = end_time;
    expire(end_time);
    last_shift_ = 0.0;
    rebase_if_needed(end_time);
    newest_.clear();
    ScanInfo info{origin, end_time, end_time, end_time, false};
    for (std::size_t i = 0; i < n; ++i) {
      if (mask != nullptr && mask[i] == 0) continue;
      newest_.push_back({points[i].x(), points[i].y(), points[i].z(), local_time(times[i])});
      if (!std::isfinite(times[i])) continue;  // the caller's mask normally drops these
      info.first_time = info.has_points ? std::min(info.first_time, times[i]) : times[i];
      info.last_time = info.has_points ? std::max(info.last_time, times[i]) : times[i];
      info.has_points = true;
    }
    push_newest();
    scans_.push_back(info);
  }

  /// Apply a rigid correction to the newest scan (delta = T_corrected * T_used^-1) and
  /// re-insert it, so that later frames search it at its corrected place.
  void correct_newest(const Eigen::Isometry3d& delta) {
    DLIVO_ENSURE(!scans_.empty(), "ShortTermMap: no scan to correct");
    grid_.pop_newest_batch();
    const Eigen::Matrix3f R = delta.linear().cast<float>();
    const Eigen::Vector3f t = delta.translation().cast<float>();
    for (search::TimedPoint& p : newest_) {
      const Eigen::Vector3f q = R * Eigen::Vector3f(p.x, p.y, p.z) + t;
      p.x = q.x();
      p.y = q.y();
      p.z = q.z();
    }
    push_newest();
    scans_.back().origin = delta * scans_.back().origin;
  }

  /// Time on the grid's float clock for an absolute time [s].
  float local_time(double t) const { return static_cast<float>(t - epoch_); }
  double epoch() const { return epoch_; }
  /// How far the last insert_scan() moved the epoch [s] (0 almost always): owners of other
  /// structures on this clock shift their times by it.
  double last_shift() const { return last_shift_; }

  /// Whether every scan in the window was taken within `tolerance` [m] of the newest origin:
  /// a fixed sensor, whose repeated scan pattern calls for the scan-sheet rule of st_normal.
  bool sensor_static(double tolerance) const {
    if (scans_.empty()) return false;
    for (const ScanInfo& s : scans_)
      if ((s.origin - scans_.back().origin).norm() > tolerance) return false;
    return true;
  }

  /// Whether some point taken at or before `t` (local clock) lies within `radius` of p: the
  /// place was already occupied then. Label-free evidence of static structure.
  bool occupied_before(const Eigen::Vector3f& p, float radius, float t) const {
    const float inv = grid_.inv_voxel_size();
    const VoxelKey own = search::voxel_of(p.x(), p.y(), p.z(), inv);
    const float r2 = radius * radius;
    auto near_p = [&](const search::TimedPoint& q) {
      const float dx = q.x - p.x(), dy = q.y - p.y(), dz = q.z - p.z();
      return dx * dx + dy * dy + dz * dz <= r2;
    };
    // p's own voxel first: on occupied structure the answer is almost always found there.
    if (occupied_in(own, t, near_p)) return true;
    const VoxelKey lo = search::voxel_of(p.x() - radius, p.y() - radius, p.z() - radius, inv);
    const VoxelKey hi = search::voxel_of(p.x() + radius, p.y() + radius, p.z() + radius, inv);
    for (std::int32_t z = lo.z; z <= hi.z; ++z)
      for (std::int32_t y = lo.y; y <= hi.y; ++y)
        for (std::int32_t x = lo.x; x <= hi.x; ++x) {
          const VoxelKey k{x, y, z};
          if (k != own && occupied_in(k, t, near_p)) return true;
        }
    return false;
  }

  /// Whether some point taken at or before `t` (local clock) lies in the box [lo, hi].
  bool occupied_before(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, float t) const {
    const float inv = grid_.inv_voxel_size();
    const VoxelKey a = search::voxel_of(lo.x(), lo.y(), lo.z(), inv);
    const VoxelKey b = search::voxel_of(hi.x(), hi.y(), hi.z(), inv);
    auto in_box = [&](const search::TimedPoint& q) {
      return q.x >= lo.x() && q.x < hi.x() && q.y >= lo.y() && q.y < hi.y() && q.z >= lo.z() &&
             q.z < hi.z();
    };
    for (std::int32_t z = a.z; z <= b.z; ++z)
      for (std::int32_t y = a.y; y <= b.y; ++y)
        for (std::int32_t x = a.x; x <= b.x; ++x)
          if (occupied_in({x, y, z}, t, in_box)) return true;
    return false;
  }

  /// Times of the earliest and the latest stored point with a finite time (local clock) [s];
  /// false if none.
  bool point_time_range(float& first, float& last) const {
    bool any = false;
    double lo = 0.0, hi = 0.0;
    for (const ScanInfo& s : scans_) {
      if (!s.has_points) continue;
      lo = any ? std::min(lo, s.first_time) : s.first_time;
      hi = any ? std::max(hi, s.last_time) : s.last_time;
      any = true;
    }
    first = local_time(lo);
    last = local_time(hi);
    return any;
  }

  /// Time between the oldest and the newest scan end in the window [s] (0 with one scan).
  double history() const {
    return scans_.empty() ? 0.0 : scans_.back().end_time - scans_.front().end_time;
  }

  const search::TimedVoxelGrid& grid() const { return grid_; }
  std::size_t num_scans() const { return scans_.size(); }
  std::size_t num_points() const { return grid_.num_points(); }

  void clear() {
    grid_.clear();
    scans_.clear();
    newest_.clear();
  }

 private:
  struct ScanInfo {
    Eigen::Vector3d origin;
    double end_time;
    double first_time, last_time;  ///< of its stored points [s]
    bool has_points;
  };

  void expire(double end_time) {
    std::size_t drop = 0;
    while (drop < scans_.size() && end_time - scans_[drop].end_time >= settings_.window - 1e-9) {
      grid_.pop_oldest_batch();
      ++drop;
    }
    if (drop > 0) scans_.erase(scans_.begin(), scans_.begin() + static_cast<std::ptrdiff_t>(drop));
  }

  /// Keep float times small: move the epoch forward in whole 64 s steps (exact in float for
  /// the differences that matter) once the clock has run 256 s past it.
  void rebase_if_needed(double end_time) {
    if (end_time - epoch_ < 256.0) return;
    const double shift = 64.0 * std::floor((end_time - epoch_ - 64.0) / 64.0);
    grid_.shift_times(static_cast<float>(shift));
    epoch_ += shift;
    last_shift_ = shift;
  }

  void push_newest() { grid_.insert_batch(newest_.data(), newest_.size()); }

  /// Whether voxel k holds a point taken at or before t for which inside(point) holds.
  template <typename Inside>
  bool occupied_in(const VoxelKey& k, float t, Inside&& inside) const {
    const auto* v = grid_.find(k);
    if (v == nullptr) return false;
    const search::TimedPoint* b = grid_.block(*v);
    const std::uint32_t mask = (1u << v->log2_capacity) - 1u;
    // Points are in time order: stop at the first one newer than t.
    for (std::uint32_t i = 0; i < v->size; ++i) {
      const search::TimedPoint& q = b[(v->head + i) & mask];
      if (q.t > t) break;
      if (inside(q)) return true;
    }
    return false;
  }

  ShortTermMapSettings settings_;
  search::TimedVoxelGrid grid_;
  std::vector<ScanInfo> scans_;
  std::vector<search::TimedPoint> newest_;
  double epoch_ = 0.0;
  double last_shift_ = 0.0;
};

}  // namespace dlivo::dynamic
