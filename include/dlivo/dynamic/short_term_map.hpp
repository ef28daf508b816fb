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
#include <limits>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/search/detail/four_points.hpp>
#include <dlivo/search/timed_voxel_grid.hpp>
#include <dlivo/search/voxel_hash.hpp>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace dlivo::dynamic {

namespace detail {

/// The bits (TimedVoxelGrid::bit_in_block) of the voxels of the block whose lowest voxel is
/// `first` that lie in the box of voxels [lo, hi].
inline std::uint64_t block_box_mask(const VoxelKey& first, const VoxelKey& lo, const VoxelKey& hi) {
  // Offsets [a, b] inside the block along one axis, as a run of bits.
  auto run = [](std::int32_t base, std::int32_t l, std::int32_t h) {
    const std::int32_t a = std::max(l - base, 0), b = std::min(h - base, 3);
    return a > b ? 0u : ((2u << b) - 1u) & ~((1u << a) - 1u);
  };
  const std::uint64_t xs = run(first.x, lo.x, hi.x), ys = run(first.y, lo.y, hi.y),
                      zs = run(first.z, lo.z, hi.z);
  // Bit x | y << 2 | z << 4: x runs inside each nibble, y picks nibbles, z picks 16-bit groups.
  std::uint64_t mask = 0;
  for (int z = 0; z < 4; ++z) {
    if ((zs >> z & 1u) == 0) continue;
    for (int y = 0; y < 4; ++y)
      if (ys >> y & 1u) mask |= xs << (4 * y + 16 * z);
  }
  return mask;
}

/// How a walk through a run of a voxel's points ended: a point taken at or before t within the
/// radius (kFound), a point taken after t first (kNewer: the walk stops there, as occupied_in's
/// does), or neither.
enum class RunAnswer { kNone, kFound, kNewer };

/// The walk of occupied_in() over pts[0..n) with the distance test, in the same order and with
/// the same arithmetic (four points at a time with SSE2).
inline RunAnswer old_point_near(const search::TimedPoint* pts, std::uint32_t n,
                                const Eigen::Vector3f& p, float r2, float t) {
  std::uint32_t i = 0;
#if defined(__SSE2__)
  const __m128 pv = search::detail::query_lanes(p);
  const __m128 r2v = _mm_set1_ps(r2), tv = _mm_set1_ps(t);
  for (; i + 4 <= n; i += 4) {
    const search::detail::FourPoints four = search::detail::four_points(pts + i, pv);
    const int near = _mm_movemask_ps(_mm_cmple_ps(four.d2, r2v));
    const int newer = _mm_movemask_ps(_mm_cmpgt_ps(four.t, tv));
    // Only the lanes before the first newer point count, as the one-at-a-time walk stops there.
    const int before =
        newer == 0 ? 0xf
                   : (1 << search::detail::lowest_set_bit(static_cast<std::uint64_t>(newer))) - 1;
    if ((near & before) != 0) return RunAnswer::kFound;
    if (newer != 0) return RunAnswer::kNewer;
  }
#endif
  for (; i < n; ++i) {
    const search::TimedPoint& q = pts[i];
    if (q.t > t) return RunAnswer::kNewer;
    const float dx = q.x - p.x(), dy = q.y - p.y(), dz = q.z - p.z();
    if (dx * dx + dy * dy + dz * dz <= r2) return RunAnswer::kFound;
  }
  return RunAnswer::kNone;
}

}  // namespace detail

struct ShortTermMapSettings {
  double window = 1.0;  ///< keep scans whose end is less than this before the newest's [s]
  /// Voxel edge of the search index [m]; speed only, not results. About half the largest
  /// search radius: a search then visits a handful of voxels, each holding the window's
  /// returns of a patch of surface. On the OS1-32 sequences of bench_dynamic, 0.16 -> 0.32
  /// took the whole stage from 6.3 to 5.7 ms per frame (office, fixed sensor), 10.1 to 8.8
  /// (office walk) and 14.6 to 10.0 (corridor walk); 0.64 is slower again.
  double voxel_size = 0.32;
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

  /// Apply a rigid correction to the newest scan (delta = T_corrected * T_used^-1), so that
  /// later frames search it at its corrected place: the grid moves its points in place
  /// (TimedVoxelGrid::move_newest_batch), as retracting and re-inserting them would leave it.
  void correct_newest(const Eigen::Isometry3d& delta) {
    DLIVO_ENSURE(!scans_.empty(), "ShortTermMap: no scan to correct");
    const Eigen::Matrix3f R = delta.linear().cast<float>();
    const Eigen::Vector3f t = delta.translation().cast<float>();
    for (search::TimedPoint& p : newest_) {
      const Eigen::Vector3f q = R * Eigen::Vector3f(p.x, p.y, p.z) + t;
      p.x = q.x();
      p.y = q.y();
      p.z = q.z();
    }
    grid_.move_newest_batch(newest_.data(), newest_.size());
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
    // p's own voxel first: on occupied structure the answer is almost always found there.
    if (const auto* v = grid_.find(own); v != nullptr && occupied_near_in(*v, t, p, r2))
      return true;
    const VoxelKey lo = search::voxel_of(p.x() - radius, p.y() - radius, p.z() - radius, inv);
    const VoxelKey hi = search::voxel_of(p.x() + radius, p.y() + radius, p.z() + radius, inv);
    return any_voxel_in(lo, hi,
                        [&](const VoxelKey& k, const search::TimedVoxelGrid::VoxelRecord& v) {
                          return k != own && occupied_near_in(v, t, p, r2);
                        });
  }

  /// Whether some point taken at or before `t` (local clock) lies in the box [lo, hi].
  bool occupied_before(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, float t) const {
    const float inv = grid_.inv_voxel_size();
    auto in_box = [&](const search::TimedPoint& q) {
      return q.x >= lo.x() && q.x < hi.x() && q.y >= lo.y() && q.y < hi.y() && q.z >= lo.z() &&
             q.z < hi.z();
    };
    return any_voxel_in(search::voxel_of(lo.x(), lo.y(), lo.z(), inv),
                        search::voxel_of(hi.x(), hi.y(), hi.z(), inv),
                        [&](const VoxelKey&, const search::TimedVoxelGrid::VoxelRecord& v) {
                          return occupied_in(v, t, in_box);
                        });
  }

  /// Call f(const TimedPoint&) for the points of every voxel that overlaps the box [lo, hi]
  /// (the caller tests the box itself), until f returns true; whether it did.
  template <typename F>
  bool any_point_near_box(const Eigen::Vector3f& lo, const Eigen::Vector3f& hi, F&& f) const {
    const float inv = grid_.inv_voxel_size();
    return any_voxel_in(search::voxel_of(lo.x(), lo.y(), lo.z(), inv),
                        search::voxel_of(hi.x(), hi.y(), hi.z(), inv),
                        [&](const VoxelKey&, const search::TimedVoxelGrid::VoxelRecord& v) {
                          const search::TimedPoint* b = grid_.block(v);
                          const std::uint32_t mask = (1u << v.log2_capacity) - 1u;
                          for (std::uint32_t i = 0; i < v.size; ++i)
                            if (f(b[(v.head + i) & mask])) return true;
                          return false;
                        });
  }

  /// The points within `radius` of p taken at or after `t` (local clock), counted up to
  /// `limit`. Every voxel keeps its points in insertion order, so the newest scans are the
  /// tail of each voxel's ring: the walk stops at the first older point, and touches only
  /// the scans that arrived since t.
  std::size_t count_taken_since(const Eigen::Vector3f& p, float radius, float t,
                                std::size_t limit) const {
    const float inv = grid_.inv_voxel_size();
    const float r2 = radius * radius;
    // The box is widened by 0.1 mm (and float rounding at the coordinates' magnitude), so
    // that rounding never leaves out a voxel holding a point within the radius.
    const float reach =
        radius + 1e-4f + 1e-6f * (std::abs(p.x()) + std::abs(p.y()) + std::abs(p.z()));
    const VoxelKey lo = search::voxel_of(p.x() - reach, p.y() - reach, p.z() - reach, inv);
    const VoxelKey hi = search::voxel_of(p.x() + reach, p.y() + reach, p.z() + reach, inv);
    std::size_t count = 0;
    any_voxel_in(lo, hi, [&](const VoxelKey&, const search::TimedVoxelGrid::VoxelRecord& v) {
      const search::TimedPoint* b = grid_.block(v);
      const std::uint32_t mask = (1u << v.log2_capacity) - 1u;
      for (std::uint32_t i = v.size; i-- > 0;) {
        const search::TimedPoint& q = b[(v.head + i) & mask];
        if (q.t < t) break;
        const float dx = q.x - p.x(), dy = q.y - p.y(), dz = q.z - p.z();
        if (dx * dx + dy * dy + dz * dz <= r2 && ++count >= limit) return true;
      }
      return false;
    });
    return count;
  }

  /// The earliest point time (local clock) of the scans that ended at or after `end_time`
  /// (absolute) [s]: every point those scans hold, or a correction moved, is that recent or
  /// more. +inf when there are none.
  float first_time_since(double end_time) const {
    double first = std::numeric_limits<double>::infinity();
    for (auto s = scans_.rbegin(); s != scans_.rend() && s->end_time >= end_time; ++s)
      if (s->has_points) first = std::min(first, s->first_time);
    return std::isfinite(first) ? local_time(first) : std::numeric_limits<float>::infinity();
  }
  /// End time of the newest scan (absolute) [s]; 0 when empty.
  double newest_end_time() const { return scans_.empty() ? 0.0 : scans_.back().end_time; }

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

  /// Whether f(key, record) holds for some stored voxel of the box of voxels [lo, hi], in no
  /// set order. Block by block (4 x 4 x 4 voxels): one lookup of a block's occupancy mask, cut
  /// to the box, names the voxels worth looking up, so empty space costs no probe.
  template <typename F>
  bool any_voxel_in(const VoxelKey& lo, const VoxelKey& hi, F&& f) const {
    using Grid = search::TimedVoxelGrid;
    const VoxelKey blo = Grid::coarse_of(lo), bhi = Grid::coarse_of(hi);
    for (std::int32_t bz = blo.z; bz <= bhi.z; ++bz)
      for (std::int32_t by = blo.y; by <= bhi.y; ++by)
        for (std::int32_t bx = blo.x; bx <= bhi.x; ++bx) {
          const VoxelKey first{4 * bx, 4 * by, 4 * bz};
          std::uint64_t voxels = grid_.block_mask(first);
          if (voxels == 0) continue;
          voxels &= detail::block_box_mask(first, lo, hi);
          for (; voxels != 0; voxels &= voxels - 1) {
            const int bit = search::detail::lowest_set_bit(voxels);
            const VoxelKey k{first.x + (bit & 3), first.y + ((bit >> 2) & 3), first.z + (bit >> 4)};
            if (const auto* v = grid_.find(k); v != nullptr && f(k, *v)) return true;
          }
        }
    return false;
  }

  /// Whether voxel v holds a point taken at or before t for which inside(point) holds.
  template <typename Inside>
  bool occupied_in(const search::TimedVoxelGrid::VoxelRecord& v, float t, Inside&& inside) const {
    const search::TimedPoint* b = grid_.block(v);
    const std::uint32_t mask = (1u << v.log2_capacity) - 1u;
    // Points are in time order: stop at the first one newer than t.
    for (std::uint32_t i = 0; i < v.size; ++i) {
      const search::TimedPoint& q = b[(v.head + i) & mask];
      if (q.t > t) break;
      if (inside(q)) return true;
    }
    return false;
  }

  /// occupied_in() with the test "within sqrt(r2) of p": the same answer, for the test that
  /// most structure checks make. A mover's place holds no old point nearby, so the walk goes
  /// through all of its voxel's older points: they are tested four at a time where SSE2 is
  /// available.
  bool occupied_near_in(const search::TimedVoxelGrid::VoxelRecord& v, float t,
                        const Eigen::Vector3f& p, float r2) const {
    const search::TimedPoint* base = grid_.block(v);
    const std::uint32_t first = std::min(v.size, (1u << v.log2_capacity) - v.head);
    const search::TimedPoint* runs[2] = {base + v.head, base};  // the ring's two runs
    const std::uint32_t lens[2] = {first, v.size - first};
    for (int seg = 0; seg < 2; ++seg) {
      const detail::RunAnswer a = detail::old_point_near(runs[seg], lens[seg], p, r2, t);
      if (a != detail::RunAnswer::kNone) return a == detail::RunAnswer::kFound;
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
