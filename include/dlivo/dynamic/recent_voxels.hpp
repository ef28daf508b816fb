// RecentVoxels: which voxels held a point of some kind recently: when last, since when without
// a break, and in how many of the last 32 frames. Backs the short-term static voxel map of the
// spatial consistency check (where persistence separates structure from the passing trace of a
// mover) and the mover memory (where recency is what counts).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/search/voxel_hash.hpp>

namespace dlivo::dynamic {

class RecentVoxels {
 public:
  explicit RecentVoxels(double voxel_size = 0.2) { set_voxel_size(voxel_size); }

  void set_voxel_size(double size) {
    DLIVO_ENSURE(size > 0.0, "RecentVoxels: voxel size must be positive");
    inv_ = static_cast<float>(1.0 / size);
    clear();
  }
  void reserve(std::size_t voxels) {
    voxels_.reserve(voxels);
    stale_.reserve(voxels);
  }

  float inv_voxel_size() const { return inv_; }
  VoxelKey key_of(const Eigen::Vector3f& p) const {
    return search::voxel_of(p.x(), p.y(), p.z(), inv_);
  }

  /// Start frame number `frame` (increasing by one per frame) at time t [s].
  void begin_frame(std::uint32_t frame) {
    frame_ = frame;
    cached_ = nullptr;
  }

  /// Record a point at time t [s on the owner's clock] in the current frame. Consecutive
  /// marks of one voxel (the usual case in scan order) cost no hash lookup. Returns whether
  /// this mark started a new streak (then the voxel's flag is cleared).
  bool mark(const Eigen::Vector3f& p, float t) {
    const VoxelKey k = key_of(p);
    Cell* v = cached_;
    if (v == nullptr || k != cached_key_) {
      auto [value, inserted] = voxels_.try_emplace(k, Cell{t, t, 1u, frame_, 0});
      cached_key_ = k;
      cached_ = value;
      if (inserted) return true;
      v = value;
    }
    v->frames = shifted(*v) | 1u;
    v->frame = frame_;
    if (t > v->last) {
      const bool restart = t - v->last > max_gap_;
      if (restart) v->first = t, v->flag = 0;  // a break: a new streak starts
      v->last = t;
      return restart;
    }
    return false;
  }

  /// A caller's byte per voxel, cleared when a streak starts (0 for unknown voxels).
  void set_flag(const Eigen::Vector3f& p, std::uint8_t flag) {
    if (Cell* v = voxels_.find(key_of(p))) v->flag = flag;
  }
  std::uint8_t flag(const Eigen::Vector3f& p) const {
    const Cell* v = voxels_.find(key_of(p));
    return v == nullptr ? 0 : v->flag;
  }
  /// The box of the voxel of p.
  void voxel_box(const Eigen::Vector3f& p, Eigen::Vector3f& lo, Eigen::Vector3f& hi) const {
    const VoxelKey k = key_of(p);
    const float s = 1.0f / inv_;
    lo =
        Eigen::Vector3f(static_cast<float>(k.x), static_cast<float>(k.y), static_cast<float>(k.z)) *
        s;
    hi = lo + Eigen::Vector3f::Constant(s);
  }

  /// Whether the voxel of p was marked at or after `since`.
  bool recent(const Eigen::Vector3f& p, float since) const {
    const Cell* v = voxels_.find(key_of(p));
    return v != nullptr && v->last >= since;
  }
  /// Whether the voxel of p was marked in at least `min_frames` of the last 32 frames.
  bool persistent(const Eigen::Vector3f& p, int min_frames) const {
    const Cell* v = voxels_.find(key_of(p));
    return v != nullptr && popcount(shifted(*v)) >= min_frames;
  }

  /// Start of the current streak of marks (marks no more than max_gap apart) of the voxel of
  /// p [s], or +infinity if it was never marked.
  float streak_start(const Eigen::Vector3f& p) const {
    const Cell* v = voxels_.find(key_of(p));
    return v == nullptr ? std::numeric_limits<float>::infinity() : v->first;
  }
  /// Marks further apart than this start a new streak [s].
  void set_max_gap(float gap) { max_gap_ = gap; }

  /// How many of the most recent frames, up to and including the current one, marked the
  /// voxel of p without a gap (0 if not marked in the current frame).
  int consecutive(const Eigen::Vector3f& p) const {
    const Cell* v = voxels_.find(key_of(p));
    if (v == nullptr) return 0;
    std::uint32_t bits = shifted(*v);
    int n = 0;
    for (; (bits & 1u) != 0 && n < 32; bits >>= 1) ++n;
    return n;
  }

  /// Drop voxels last marked before `since`.
  void prune(float since) {
    cached_ = nullptr;
    stale_.clear();
    voxels_.for_each([&](const VoxelKey& k, const Cell& v) {
      if (v.last < since) stale_.push_back(k);
    });
    for (const VoxelKey& k : stale_) voxels_.erase(k);
  }

  /// Move every stored time by -dt (the owner moved its clock epoch forward by dt).
  void shift_times(float dt) {
    cached_ = nullptr;
    stale_.clear();
    voxels_.for_each([&](const VoxelKey& k, const Cell&) { stale_.push_back(k); });
    for (const VoxelKey& k : stale_) {
      Cell* v = voxels_.find(k);
      v->first -= dt;
      v->last -= dt;
    }
  }

  std::size_t size() const { return voxels_.size(); }
  bool empty() const { return voxels_.empty(); }
  void clear() {
    voxels_.clear();
    cached_ = nullptr;
  }

 private:
  struct Cell {
    float first;           ///< start of the current streak [s]
    float last;            ///< last mark [s]
    std::uint32_t frames;  ///< bit i: marked i frames before `frame`
    std::uint32_t frame;   ///< frame of the last mark
    std::uint8_t flag;     ///< the caller's
  };

  /// The frame bits of v as seen from the current frame.
  std::uint32_t shifted(const Cell& v) const {
    const std::uint32_t age = frame_ - v.frame;
    return age >= 32 ? 0u : v.frames << age;
  }
  static int popcount(std::uint32_t x) {
    int n = 0;
    for (; x != 0; x &= x - 1) ++n;
    return n;
  }

  float inv_ = 5.0f;
  float max_gap_ = 0.35f;
  std::uint32_t frame_ = 0;
  search::VoxelHashMap<Cell> voxels_;
  std::vector<VoxelKey> stale_;
  VoxelKey cached_key_;
  Cell* cached_ = nullptr;
};

}  // namespace dlivo::dynamic
