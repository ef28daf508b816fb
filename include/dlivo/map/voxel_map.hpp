// The long-term static map: a bounded voxel hash of world points with exact k-nearest-neighbour
// search over a ring of voxels, eviction of far voxels and a least-recently-observed cap.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include <dlivo/core/ensure.hpp>
#include <dlivo/core/large_table_allocator.hpp>
#include <dlivo/core/voxel_key.hpp>
#include <dlivo/map/detail/voxel_index.hpp>

namespace dlivo::map {

struct VoxelMapSettings {
  double voxel_size = 0.5;          ///< edge of a map voxel [m]
  int max_points_per_voxel = 20;    ///< a full voxel takes no more points []
  double min_point_spacing = 0.05;  ///< a point closer than this to one in its voxel is dropped [m]
  /// Voxels whose centre is farther than this from the sensor are dropped [m]; <= 0: never.
  double eviction_radius = 150.0;
  /// The far-voxel sweep runs when the sensor moved this much since the last sweep [m].
  double eviction_check_distance = 2.0;
  /// Hard cap on the number of voxels: when full, the least recently observed voxel (the one
  /// that received or was offered a point longest ago) is dropped first [].
  std::size_t max_voxels = 500000;
  /// Neighbour search visits the voxels within this many voxels of the query's voxel along
  /// each axis (1: 27 voxels, 2: 125 voxels) [].
  int search_ring = 1;
};

namespace detail {
/// A number no map state has carried before: each change of any map draws a new one, so two
/// equal revisions mean the same contents (a copy included).
inline std::uint64_t next_map_revision() {
  static std::atomic<std::uint64_t> last{0};
  return last.fetch_add(1, std::memory_order_relaxed) + 1;
}
}  // namespace detail

/// A map point returned by a neighbour query.
struct Neighbor {
  Eigen::Vector3f p = Eigen::Vector3f::Zero();  ///< world position [m]
  float squared_distance = 0.0f;                ///< to the query [m^2]
};

/// Points live in a pool of fixed-size voxel blocks indexed by an open-addressing hash table
/// (linear probing, backward-shift deletion) and threaded on an intrusive LRU list. The pool and
/// the table only grow while the map grows, and both are capped by `max_voxels`, so memory is
/// bounded and a warm map allocates nothing. knn is const and keeps no state: queries may run
/// concurrently.
class VoxelMap {
 public:
  static constexpr int kMaxK = 64;               ///< largest k a query may ask for
  static constexpr int kMaxPointsPerVoxel = 64;  ///< largest max_points_per_voxel

  explicit VoxelMap(const VoxelMapSettings& settings = {}) : s_(settings) {
    DLIVO_ENSURE(s_.voxel_size > 0.0, "VoxelMap: voxel_size must be positive");
    DLIVO_ENSURE(s_.max_points_per_voxel >= 1 && s_.max_points_per_voxel <= kMaxPointsPerVoxel,
                 "VoxelMap: max_points_per_voxel must be in [1, 64]");
    DLIVO_ENSURE(s_.max_voxels >= 1 && s_.max_voxels < (std::size_t{1} << 30),
                 "VoxelMap: max_voxels must be in [1, 2^30)");
    DLIVO_ENSURE(s_.search_ring >= 0 && s_.search_ring <= 2,
                 "VoxelMap: search_ring must be 0, 1 or 2");
    inv_size_ = 1.0 / s_.voxel_size;
  }

  const VoxelMapSettings& settings() const { return s_; }
  std::size_t num_voxels() const { return size_; }
  std::size_t num_points() const { return num_points_; }
  bool empty() const { return num_points_ == 0; }
  /// Changes whenever the map may have changed (insert, eviction, clear) and is never shared
  /// by two different contents: a result computed from the map stays valid while it is equal.
  std::uint64_t revision() const { return revision_; }

  /// Heap memory held by the map [bytes], capacity included.
  std::size_t memory_bytes() const {
    return points_.capacity() * sizeof(Eigen::Vector3f) + keys_.capacity() * sizeof(VoxelKey) +
           counts_.capacity() * sizeof(std::uint16_t) +
           (prev_.capacity() + next_.capacity() + free_.capacity()) * sizeof(std::int32_t) +
           index_.memory_bytes();
  }

  void clear() {
    points_.clear();
    keys_.clear();
    counts_.clear();
    prev_.clear();
    next_.clear();
    free_.clear();
    index_.clear();
    size_ = num_points_ = 0;
    head_ = tail_ = -1;
    have_sweep_ = false;
    revision_ = detail::next_map_revision();
  }

  /// Inserts `count` world points (`point_of(i)` gives point i) observed from
  /// `sensor_position`; runs the far-voxel sweep first when the sensor moved enough.
  /// Returns the number of points actually stored.
  template <typename PointOf>
  std::size_t insert(std::size_t count, PointOf&& point_of,
                     const Eigen::Vector3d& sensor_position) {
    revision_ = detail::next_map_revision();
    maybe_sweep(sensor_position);
    std::size_t added = 0;
    const float spacing2 = static_cast<float>(s_.min_point_spacing * s_.min_point_spacing);
    for (std::size_t i = 0; i < count; ++i) {
      const Eigen::Vector3f p = point_of(i).template cast<float>();
      if (!p.allFinite()) continue;
      const VoxelKey key = voxel_key(p, inv_size_);
      std::int32_t v = find(key);
      if (v < 0) v = create(key);
      touch(v);
      std::uint16_t& n = counts_[static_cast<std::size_t>(v)];
      if (n >= s_.max_points_per_voxel) continue;
      Eigen::Vector3f* block = block_of(v);
      bool crowded = false;
      for (int j = 0; j < n && !crowded; ++j) crowded = (block[j] - p).squaredNorm() < spacing2;
      if (crowded) continue;
      block[n++] = p;
      ++num_points_;
      ++added;
    }
    return added;
  }

  /// Convenience overload for a vector of Eigen 3-vectors.
  template <typename Vec>
  std::size_t insert(const std::vector<Vec>& points, const Eigen::Vector3d& sensor_position) {
    return insert(
        points.size(), [&](std::size_t i) -> const Vec& { return points[i]; }, sensor_position);
  }

  /// The k nearest map points to `query` no farther than `max_distance` [m], written to
  /// out[0..found) in ascending distance; returns found (<= k). Exact among the points of the
  /// (2 search_ring + 1)^3 voxels around the query's voxel: voxels are visited in order of
  /// their lower-bound distance and skipped when they cannot hold a closer point, which prunes
  /// without changing the result. Every point within guaranteed_radius(query) is in the ring.
  int knn(const Eigen::Vector3f& query, int k, float max_distance, Neighbor* out) const {
    DLIVO_ENSURE(k >= 1 && k <= kMaxK, "VoxelMap::knn: k must be in [1, 64]");
    if (size_ == 0 || !query.allFinite()) return 0;
    const float max_d2 = max_distance * max_distance;
    const VoxelKey base = voxel_key(query, inv_size_);
    const int r = s_.search_ring;
    // Distance from the query to the lower and upper faces of its voxel, per axis, in double
    // and shrunk by 10 um: a lower bound must never exceed the true distance, or rounding
    // could prune a voxel that holds a neighbour.
    std::array<double, 3> lo{}, hi{};
    const std::array<std::int32_t, 3> b{base.x, base.y, base.z};
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::clamp(static_cast<double>(query[a]) - b[a] * s_.voxel_size, 0.0, s_.voxel_size);
      hi[a] = s_.voxel_size - lo[a];
    }
    // Squared lower bound per axis and offset: bound2[a][o + r].
    std::array<std::array<float, 5>, 3> bound2{};
    for (int a = 0; a < 3; ++a) {
      for (int o = -r; o <= r; ++o) {
        double d = 0.0;
        if (o != 0) d = (o < 0 ? lo[a] : hi[a]) + (std::abs(o) - 1) * s_.voxel_size - 1e-5;
        const float f = d > 0.0 ? static_cast<float>(d) : 0.0f;
        bound2[static_cast<std::size_t>(a)][static_cast<std::size_t>(o + r)] = f * f;
      }
    }
    int found = 0;
    auto visit = [&](const VoxelKey& key) {
      const std::int32_t v = find(key);
      if (v < 0) return;
      const Eigen::Vector3f* block = block_of(v);
      const int n = counts_[static_cast<std::size_t>(v)];
      // Distances first, in a branch-free loop the compiler vectorises; then the few
      // candidates that beat the current k-th distance are inserted.
      std::array<float, kMaxPointsPerVoxel> d2;
      for (int j = 0; j < n; ++j)
        d2[static_cast<std::size_t>(j)] = (block[j] - query).squaredNorm();
      float bound = found == k ? out[k - 1].squared_distance : max_d2;
      for (int j = 0; j < n; ++j) {
        const float dj = d2[static_cast<std::size_t>(j)];
        if (dj > bound || (found == k && dj >= bound)) continue;
        int pos = found < k ? found++ : k - 1;
        while (pos > 0 && out[pos - 1].squared_distance > dj) {
          out[pos] = out[pos - 1];
          --pos;
        }
        out[pos].p = block[j];
        out[pos].squared_distance = dj;
        if (found == k) bound = out[k - 1].squared_distance;
      }
    };
    // The query's own voxel first: it usually yields k candidates, whose worst distance then
    // prunes most of the ring before any hash lookup. Per axis, only the offsets whose bound
    // beats that distance are kept (usually 0 and at most one side), so the remaining loop
    // enumerates a handful of voxels instead of the whole ring.
    visit_first(base, query, k, max_d2, out, found);
    float limit = found == k ? out[k - 1].squared_distance : max_d2;
    std::array<std::array<int, 5>, 3> offs{};
    std::array<int, 3> n_offs{};
    for (int a = 0; a < 3; ++a) {
      const auto ai = static_cast<std::size_t>(a);
      for (int o = -r; o <= r; ++o) {
        if (bound2[ai][static_cast<std::size_t>(o + r)] <= limit)
          offs[ai][static_cast<std::size_t>(n_offs[ai]++)] = o;
      }
    }
    for (int ix = 0; ix < n_offs[0]; ++ix) {
      const int ox = offs[0][static_cast<std::size_t>(ix)];
      const float bx = bound2[0][static_cast<std::size_t>(ox + r)];
      for (int iy = 0; iy < n_offs[1]; ++iy) {
        const int oy = offs[1][static_cast<std::size_t>(iy)];
        const float bxy = bx + bound2[1][static_cast<std::size_t>(oy + r)];
        if (bxy > limit) continue;
        for (int iz = 0; iz < n_offs[2]; ++iz) {
          const int oz = offs[2][static_cast<std::size_t>(iz)];
          if (ox == 0 && oy == 0 && oz == 0) continue;
          const float b = bxy + bound2[2][static_cast<std::size_t>(oz + r)];
          if (b > limit || (found == k && b >= out[k - 1].squared_distance)) continue;
          visit({base.x + ox, base.y + oy, base.z + oz});
          if (found == k) limit = out[k - 1].squared_distance;
        }
      }
    }
    return found;
  }

  /// Radius around `query` inside which every map point lies in the searched voxel ring [m].
  float guaranteed_radius(const Eigen::Vector3f& query) const {
    return face_distance(query) + static_cast<float>(s_.search_ring * s_.voxel_size) - 1e-5f;
  }

  /// Distance from `query` to the nearest face of its voxel, less 10 um for rounding [m]: a
  /// query moved by less stays in its voxel, so knn() searches the same ring of voxels.
  float face_distance(const Eigen::Vector3f& query) const {
    const VoxelKey base = voxel_key(query, inv_size_);
    const std::array<std::int32_t, 3> b{base.x, base.y, base.z};
    double m = s_.voxel_size;
    for (int a = 0; a < 3; ++a) {
      const double lo =
          std::clamp(static_cast<double>(query[a]) - b[a] * s_.voxel_size, 0.0, s_.voxel_size);
      m = std::min(m, std::min(lo, s_.voxel_size - lo));
    }
    return static_cast<float>(m) - 1e-5f;
  }

  /// Drops every voxel whose centre is farther than `radius` from `centre`. Returns the number
  /// of voxels dropped.
  std::size_t evict_beyond(const Eigen::Vector3d& centre, double radius) {
    revision_ = detail::next_map_revision();
    std::size_t dropped = 0;
    const double r2 = radius * radius;
    for (std::int32_t v = tail_; v >= 0;) {
      const std::int32_t newer = prev_[static_cast<std::size_t>(v)];
      const VoxelKey& k = keys_[static_cast<std::size_t>(v)];
      const Eigen::Vector3d c =
          (Eigen::Vector3d(k.x, k.y, k.z) + Eigen::Vector3d::Constant(0.5)) * s_.voxel_size;
      if ((c - centre).squaredNorm() > r2) {
        remove(v);
        ++dropped;
      }
      v = newer;
    }
    return dropped;
  }

  /// Calls f(const Eigen::Vector3f&) for every map point, most recently observed voxels first.
  template <typename F>
  void for_each_point(F&& f) const {
    for (std::int32_t v = head_; v >= 0; v = next_[static_cast<std::size_t>(v)]) {
      const Eigen::Vector3f* block = block_of(v);
      for (int j = 0; j < counts_[static_cast<std::size_t>(v)]; ++j) f(block[j]);
    }
  }

  /// All map points (allocates: for export and tests, not for the per-frame path).
  std::vector<Eigen::Vector3f> points() const {
    std::vector<Eigen::Vector3f> out;
    out.reserve(num_points_);
    for_each_point([&](const Eigen::Vector3f& p) { out.push_back(p); });
    return out;
  }

 private:
  /// The k nearest points of voxel `key` within max_d2 into an empty `out`, as visit() in
  /// knn() would insert them: sorted by (distance, position in the voxel), which is the order
  /// of insertion with ties kept in visit order. The pairs sort as integers (a non-negative
  /// float's bits order as its value), so the sort moves one word per step, not a neighbour.
  void visit_first(const VoxelKey& key, const Eigen::Vector3f& query, int k, float max_d2,
                   Neighbor* out, int& found) const {
    const std::int32_t v = find(key);
    if (v < 0) return;
    const Eigen::Vector3f* block = block_of(v);
    const int n = counts_[static_cast<std::size_t>(v)];
    std::array<float, kMaxPointsPerVoxel> d2;
    for (int j = 0; j < n; ++j) d2[static_cast<std::size_t>(j)] = (block[j] - query).squaredNorm();
    std::array<std::uint64_t, kMaxK> order;
    int m = 0;
    for (int j = 0; j < n; ++j) {
      const float dj = d2[static_cast<std::size_t>(j)];
      if (!(dj <= max_d2)) continue;
      std::uint32_t bits;
      std::memcpy(&bits, &dj, sizeof bits);
      const std::uint64_t cur = (std::uint64_t{bits} << 32) | static_cast<std::uint32_t>(j);
      if (m == k && cur >= order[static_cast<std::size_t>(k - 1)]) continue;
      int pos = m < k ? m++ : k - 1;
      for (; pos > 0 && order[static_cast<std::size_t>(pos - 1)] > cur; --pos)
        order[static_cast<std::size_t>(pos)] = order[static_cast<std::size_t>(pos - 1)];
      order[static_cast<std::size_t>(pos)] = cur;
    }
    found = m;
    for (int t = 0; t < found; ++t) {
      const std::uint64_t o = order[static_cast<std::size_t>(t)];
      const std::uint32_t bits = static_cast<std::uint32_t>(o >> 32);
      std::memcpy(&out[t].squared_distance, &bits, sizeof bits);
      out[t].p = block[static_cast<std::uint32_t>(o)];
    }
  }

  Eigen::Vector3f* block_of(std::int32_t v) {
    return points_.data() +
           static_cast<std::size_t>(v) * static_cast<std::size_t>(s_.max_points_per_voxel);
  }
  const Eigen::Vector3f* block_of(std::int32_t v) const {
    return points_.data() +
           static_cast<std::size_t>(v) * static_cast<std::size_t>(s_.max_points_per_voxel);
  }

  std::int32_t find(const VoxelKey& key) const { return index_.find(key); }

  std::int32_t create(const VoxelKey& key) {
    if (size_ >= s_.max_voxels) remove(tail_);
    std::int32_t v;
    if (!free_.empty()) {
      v = free_.back();
      free_.pop_back();
    } else {
      v = static_cast<std::int32_t>(keys_.size());
      keys_.emplace_back();
      counts_.push_back(0);
      prev_.push_back(-1);
      next_.push_back(-1);
      points_.resize(points_.size() + static_cast<std::size_t>(s_.max_points_per_voxel));
    }
    const std::size_t sv = static_cast<std::size_t>(v);
    keys_[sv] = key;
    counts_[sv] = 0;
    prev_[sv] = -1;
    next_[sv] = head_;
    if (head_ >= 0) prev_[static_cast<std::size_t>(head_)] = v;
    head_ = v;
    if (tail_ < 0) tail_ = v;
    ++size_;
    index_.insert(key, v, size_);
    return v;
  }

  void unlink(std::int32_t v) {
    const std::size_t sv = static_cast<std::size_t>(v);
    const std::int32_t p = prev_[sv], n = next_[sv];
    if (p >= 0)
      next_[static_cast<std::size_t>(p)] = n;
    else
      head_ = n;
    if (n >= 0)
      prev_[static_cast<std::size_t>(n)] = p;
    else
      tail_ = p;
    prev_[sv] = next_[sv] = -1;
  }

  void touch(std::int32_t v) {
    if (v == head_) return;
    unlink(v);
    const std::size_t sv = static_cast<std::size_t>(v);
    next_[sv] = head_;
    if (head_ >= 0) prev_[static_cast<std::size_t>(head_)] = v;
    head_ = v;
    if (tail_ < 0) tail_ = v;
  }

  void remove(std::int32_t v) {
    const std::size_t sv = static_cast<std::size_t>(v);
    index_.erase(keys_[sv]);
    unlink(v);
    num_points_ -= counts_[sv];
    counts_[sv] = 0;
    free_.push_back(v);
    --size_;
  }

  void maybe_sweep(const Eigen::Vector3d& sensor) {
    if (s_.eviction_radius <= 0.0 || !sensor.allFinite()) return;
    if (have_sweep_ && (sensor - last_sweep_).norm() < s_.eviction_check_distance) return;
    evict_beyond(sensor, s_.eviction_radius);
    last_sweep_ = sensor;
    have_sweep_ = true;
  }

  VoxelMapSettings s_;
  double inv_size_ = 2.0;
  LargeVector<Eigen::Vector3f> points_;  ///< voxel v owns [v * max_points, (v + 1) * max_points)
  std::vector<VoxelKey> keys_;
  std::vector<std::uint16_t> counts_;
  std::vector<std::int32_t> prev_, next_;  ///< LRU list: head_ most recent, tail_ oldest
  std::vector<std::int32_t> free_;         ///< pool slots of evicted voxels, reused first
  detail::VoxelIndex index_;
  std::size_t size_ = 0;
  std::size_t num_points_ = 0;
  std::int32_t head_ = -1, tail_ = -1;
  Eigen::Vector3d last_sweep_ = Eigen::Vector3d::Zero();
  bool have_sweep_ = false;
  std::uint64_t revision_ = detail::next_map_revision();
};

}  // namespace dlivo::map
