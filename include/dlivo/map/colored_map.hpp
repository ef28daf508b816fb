// The output static map: one colored point per occupied voxel, streamed out as points arrive,
// with a memory bound (voxels far behind the sensor are forgotten, not lost: they were written).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include <dlivo/core/ensure.hpp>
#include <dlivo/core/time.hpp>
#include <dlivo/core/voxel_key.hpp>
#include <dlivo/map/detail/packed_voxel_set.hpp>

namespace dlivo::map {

struct ColoredMapSettings {
  double voxel_size = 0.02;          ///< one output point per voxel of this edge [m]
  double forget_radius = 100.0;      ///< voxels farther than this from the sensor are forgotten [m]
  std::size_t sweep_every = 200000;  ///< insertions between two forgetting sweeps, at least
  /// insertions between two sweeps, at least this share of the voxels held: a sweep passes over
  /// the whole index, so its cost stays proportional to the insertions since the last one
  /// (with a fixed count, a grown map would pay more per insertion) [].
  double sweep_share = 0.25;
};

struct ColoredPoint {
  Eigen::Vector3f p = Eigen::Vector3f::Zero();  ///< world frame [m]
  std::array<std::uint8_t, 3> rgb{255, 255, 255};
  /// Stamp of the camera image the colour was taken from; 0 when it is the intensity gray
  /// (no camera, or the point was not seen unoccluded by the image) [ns].
  TimeNs color_stamp_ns = 0;
  bool camera_colored() const { return color_stamp_ns != 0; }
};

/// Decides which static points enter the output map: the first point of each voxel. It keeps
/// only the voxels' keys (8 bytes each, detail/packed_voxel_set.hpp); the points themselves are
/// written out. A revisit after forgetting may add a second point to a voxel, which is harmless
/// for a map on disk.
class ColoredMap {
 public:
  explicit ColoredMap(const ColoredMapSettings& settings = {})
      : settings_(settings), inv_voxel_(1.0 / settings.voxel_size) {
    DLIVO_ENSURE(settings.voxel_size > 0, "colored map: voxel_size must be positive");
    DLIVO_ENSURE(settings.forget_radius > 0, "colored map: forget_radius must be positive");
    DLIVO_ENSURE(settings.sweep_share >= 0, "colored map: sweep_share must be non-negative");
  }

  /// True when `p` opens a new voxel (the caller then writes the point out).
  bool try_insert(const Eigen::Vector3f& p) {
    const bool inserted = occupied_.insert(voxel_key(p, inv_voxel_));
    if (inserted && ++since_sweep_ >= settings_.sweep_every &&
        static_cast<double>(since_sweep_) >=
            settings_.sweep_share * static_cast<double>(occupied_.size()))
      due_sweep_ = true;
    return inserted;
  }

  /// Hint that try_insert(p) follows soon (see PackedVoxelSet::prefetch).
  void prefetch(const Eigen::Vector3f& p) const { occupied_.prefetch(voxel_key(p, inv_voxel_)); }

  /// Frees the voxel of `p` again (a point that was taken back, e.g. found to be a mover).
  void forget(const Eigen::Vector3f& p) { occupied_.erase(voxel_key(p, inv_voxel_)); }

  /// Forgets far voxels when a sweep is due; call once per frame with the sensor position.
  void maintain(const Eigen::Vector3f& sensor) {
    if (!due_sweep_) return;
    due_sweep_ = false;
    since_sweep_ = 0;
    // Offsets are below 2^21 per axis, so the squared distance is an exact integer: comparing
    // it with floor(r^2) decides as the real-valued comparison would, in integer arithmetic.
    const double r_vox = settings_.forget_radius * inv_voxel_;
    const auto r2 = static_cast<std::int64_t>(std::floor(std::min(r_vox * r_vox, 1e18)));
    occupied_.retain(voxel_key(sensor, inv_voxel_),
                     [r2](std::int32_t dx, std::int32_t dy, std::int32_t dz) {
                       const std::int64_t x = dx, y = dy, z = dz;
                       return x * x + y * y + z * z <= r2;
                     });
  }

  std::size_t voxels_in_memory() const { return occupied_.size(); }
  std::size_t memory_bytes() const { return occupied_.memory_bytes(); }
  const ColoredMapSettings& settings() const { return settings_; }

 private:
  ColoredMapSettings settings_;
  double inv_voxel_;
  detail::PackedVoxelSet occupied_;
  std::size_t since_sweep_ = 0;
  bool due_sweep_ = false;
};

}  // namespace dlivo::map
