// StableReadings: which query voxels (world-fixed, at the coarsest reading level) read stable
// recently, so that unchanged static structure need not have its S-T normal computed at every
// frame.
//
// Static structure dominates a scan and reads stable frame after frame; its S-T normals are
// most of the detector's cost. A voxel's reading is reused only while two things hold: the
// voxel read stable at a full S-T evaluation within the last `max_age` frames (so every voxel
// is read in full at least once every max_age + 1 frames), and the caller's change test
// passes (the place of the new query point was already occupied a while ago; a mover entering
// the voxel fails it, and any reading that is not stable drops the voxel from the record).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/core/voxel_key.hpp>
#include <dlivo/search/voxel_hash.hpp>

namespace dlivo::dynamic {

struct StableReuseSettings {
  /// A stable reading is reused for at most this many frames after the full evaluation
  /// that produced it [count]; 0: every query voxel is evaluated at every frame.
  int max_age = 7;
  /// Change test: the new query point must lie within this distance of a point the
  /// short-term map held at least `min_history` earlier [m] ...
  double radius = 0.06;
  /// ... or within this much per metre of range, if larger [m/m] (sample spacing grows with
  /// range).
  double radius_per_metre = 0.01;
  double min_history = 0.2;  ///< [s]; two sweeps at 10 Hz
};

class StableReadings {
 public:
  void reserve(std::size_t voxels) {
    frames_.reserve(voxels);
    stale_.reserve(voxels);
  }

  /// Whether voxel `key` read stable at a full evaluation no more than max_age frames before
  /// `frame`.
  bool fresh(const VoxelKey& key, std::uint32_t frame, int max_age) const {
    const std::uint32_t* f = frames_.find(key);
    return f != nullptr && frame - *f <= static_cast<std::uint32_t>(max_age);
  }

  /// Record the result of a full evaluation of voxel `key` at `frame`.
  void record(const VoxelKey& key, std::uint32_t frame, bool stable) {
    if (stable) {
      *frames_.try_emplace(key, frame).first = frame;
    } else {
      frames_.erase(key);
    }
  }

  /// Forget the voxels whose last stable reading is older than max_age frames.
  void prune(std::uint32_t frame, int max_age) {
    stale_.clear();
    frames_.for_each([&](const VoxelKey& k, const std::uint32_t& f) {
      if (frame - f > static_cast<std::uint32_t>(max_age)) stale_.push_back(k);
    });
    for (const VoxelKey& k : stale_) frames_.erase(k);
  }

  std::size_t size() const { return frames_.size(); }
  void clear() { frames_.clear(); }

 private:
  search::VoxelHashMap<std::uint32_t> frames_;
  std::vector<VoxelKey> stale_;
};

}  // namespace dlivo::dynamic
